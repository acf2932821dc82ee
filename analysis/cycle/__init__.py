"""The temperature cycle: its parameters, the search box and the sampling plan."""
