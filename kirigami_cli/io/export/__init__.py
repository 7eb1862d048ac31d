"""File formats for a :class:`~kirigami_cli.geometry.layout.CutLayout` and reports.

Writers are pure: they return ``str`` / ``bytes`` and never touch the
filesystem; :func:`write_outputs` is the only function here that writes files.
"""

from kirigami_cli.io.export.dxf import dxf_string
from kirigami_cli.io.export.files import write_outputs
from kirigami_cli.io.export.preview import preview_png
from kirigami_cli.io.export.report import checksums, report_json, report_listing
from kirigami_cli.io.export.svg import svg_string

__all__ = [
    "checksums",
    "dxf_string",
    "preview_png",
    "report_json",
    "report_listing",
    "svg_string",
    "write_outputs",
]
