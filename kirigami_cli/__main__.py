"""``python -m kirigami_cli``: the ``kirigami`` command."""

from kirigami_cli.cli import main

main()
