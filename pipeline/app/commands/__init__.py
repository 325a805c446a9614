"""The ``rotosynth`` commands, ``cmd_<name>(args) -> int`` each, given the parsed
arguments (:mod:`pipeline.app.cli` builds the parser); stage imports are deferred to the
command that needs them."""
