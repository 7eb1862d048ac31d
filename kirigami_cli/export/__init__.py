"""File formats for a :class:`~kirigami_cli.layout.CutLayout` and reports.

Writers are pure: they return ``str`` / ``bytes`` and never touch the
filesystem; :func:`write_outputs` is the only function here that writes files.
"""

from .dxf import dxf_string
from .files import write_outputs
from .preview import preview_png
from .report import checksums, report_json
from .svg import svg_string

__all__ = ["checksums", "dxf_string", "preview_png", "report_json", "svg_string", "write_outputs"]
