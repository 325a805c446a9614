"""The ``rotosynth`` commands, ``cmd_<name>(args) -> int`` each, given the parsed
arguments (:mod:`pipeline.cli` builds the parser); stage imports are deferred to the
command that needs them."""
