"""One module per ``learn2fold`` command."""
