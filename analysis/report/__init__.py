"""The run summary, its tables and renderings, and the plots."""
