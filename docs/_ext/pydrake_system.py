"""A Sphinx extension for Drake's ``.. pydrake_system::`` blocks.

Drake documents the ports of a system with a YAML block in its docstring::

    .. pydrake_system::

        name: StcQpController
        input_ports:
        - configuration
        - end_effector_external_force (optional)
        output_ports:
        - velocity_command

Drake's own documentation renders these with an extension that the pip wheel
does not ship (``doc/pydrake/pydrake_sphinx_extension.py``). This one draws the
same picture: the system's name in a box, its input ports on the left with
arrows into it, its output ports on the right with arrows out. HTML builders get
a table; every other builder (text, LaTeX, man) gets the same diagram as text.
A port marked ``(optional)`` is drawn with the mark in italics.
"""

from html import escape

import yaml
from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx import addnodes

OPTIONAL = "(optional)"


def parse_system(text):
    """(name, input ports, output ports) of a block's YAML; raises ValueError."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ValueError(f"the block is not YAML: {error}") from None
    if not isinstance(data, dict):
        raise ValueError("the block must be a mapping with 'name', 'input_ports' and 'output_ports'")
    unknown = set(data) - {"name", "input_ports", "output_ports"}
    if unknown:
        raise ValueError(f"unknown keys {sorted(unknown)}; expected name, input_ports, output_ports")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise ValueError("the block has no 'name'")
    ports = []
    for key in ("input_ports", "output_ports"):
        value = data.get(key) or []
        if not isinstance(value, list) or not all(isinstance(port, str) for port in value):
            raise ValueError(f"'{key}' must be a list of port names")
        ports.append([port.strip() for port in value])
    if not ports[0] and not ports[1]:
        raise ValueError(f"system '{name}' lists no ports")
    return name.strip(), ports[0], ports[1]


def _port_html(port):
    if port.endswith(OPTIONAL):
        return f"{escape(port[:-len(OPTIONAL)].rstrip())} <em>{OPTIONAL}</em>"
    return escape(port)


def system_html(name, inputs, outputs):
    """The diagram as an HTML table: inputs, the system's box, outputs."""
    cell = "padding:3px 0;white-space:nowrap;border:none;background:none"
    def column(ports, align, arrow_before):
        if not ports:
            return ""
        rows = "".join(
            f'<tr><td style="text-align:{align};{cell}">'
            + (f"&rarr; {_port_html(port)}" if arrow_before else f"{_port_html(port)} &rarr;")
            + "</td></tr>" for port in ports)
        return (f'<td style="vertical-align:middle;border:none;padding:0 4px">'
                f'<table style="border-collapse:collapse;border:none;margin:0">{rows}</table></td>')
    box = ('<td style="vertical-align:middle;border:2px solid #333;background:#f0f0f0;'
           f'padding:8px 20px;font-weight:bold;white-space:nowrap">{escape(name)}</td>')
    return ('<div class="pydrake-system" style="overflow-x:auto;margin:1em 0">'
            '<table style="border-collapse:collapse;border:none;margin:0 auto"><tr>'
            + column(inputs, "right", False) + box + column(outputs, "left", True)
            + "</tr></table></div>")


def system_text(name, inputs, outputs):
    """The diagram in plain ASCII, for builders other than HTML."""
    width = len(name) + 4
    height = max(len(inputs), len(outputs), 1) + 2
    left = max((len(port) for port in inputs), default=0)
    middle = (height - 1) // 2
    lines = []
    for row in range(height):
        inner = row - 1
        if 0 <= inner < len(inputs):
            text = inputs[inner].ljust(left) + " --->"
        else:
            text = " " * (left + 5 if inputs else 0)
        if row in (0, height - 1):
            text += "+" + "-" * width + "+"
        elif row == middle:
            text += "|" + name.center(width) + "|"
        else:
            text += "|" + " " * width + "|"
        if 0 <= inner < len(outputs):
            text += "---> " + outputs[inner]
        lines.append(text.rstrip())
    return "\n".join(lines)


class PydrakeSystemDirective(Directive):
    """``.. pydrake_system::`` with the block's YAML as its content."""

    has_content = True

    def run(self):
        try:
            name, inputs, outputs = parse_system("\n".join(self.content))
        except ValueError as error:
            raise self.error(f"pydrake_system: {error}")
        html = addnodes.only(expr="html")
        html += nodes.raw("", system_html(name, inputs, outputs), format="html")
        text = addnodes.only(expr="not html")
        text += nodes.literal_block("", system_text(name, inputs, outputs))
        return [html, text]


def setup(app):
    app.add_directive("pydrake_system", PydrakeSystemDirective)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
