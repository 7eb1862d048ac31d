"""Where files enter and leave: bounded reads, target files, DXF import, exporters."""
