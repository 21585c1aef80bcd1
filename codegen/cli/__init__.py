"""The command line (cli: generate, runtime, and the dispatch of every command), plan and check
(cli_plan), plot (plot), sweep (cli_sweep), the report written beside the C (report), and the
references written from the parsers and docstrings (cli_doc, api_doc).

May import: everything of contactgen (it is the top of the dependency order); nothing imports it
but contactgen.__main__ and the console script.
"""
