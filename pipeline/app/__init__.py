"""The application: the CLI parser and its commands, the whole pipeline (run) and batches; the only floor that sees every stage."""
