"""The edge shared by the two applications (the command line and the studio): see
:mod:`pipeline.edge.edit`."""
