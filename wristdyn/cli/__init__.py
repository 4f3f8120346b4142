"""The command line, its set-up files, the demo and the text report."""
