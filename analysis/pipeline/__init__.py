"""The workflow's side: the config, the results layout, the steps the rules call, the CLI."""
