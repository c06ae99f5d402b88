"""Human-readable documentation of a block, shipped in each FMU's ``documentation/`` folder."""

from __future__ import annotations

import html
from pathlib import Path

from ..core import Block


def _row(cells) -> str:
    return "<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in cells) + "</tr>"


def block_documentation_html(block_class: type[Block], fmu_name: str) -> str:
    """An HTML page: what the block models and every variable with unit, range and meaning."""
    block = block_class()
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(fmu_name)}</title>",
             "<style>body{font-family:sans-serif;max-width:60em;margin:2em}"
             "td,th{border:1px solid #ccc;padding:.2em .5em}table{border-collapse:collapse}</style></head><body>",
             f"<h1>{html.escape(fmu_name)}</h1>",
             f"<p>{html.escape(block_class.description)}</p>"]
    doc = (block_class.__doc__ or "").strip()
    if doc:
        parts.append(f"<pre>{html.escape(doc)}</pre>")
    experiment = block_class.default_experiment
    parts.append(f"<p>Default experiment: start {experiment.start_time:g} s, stop {experiment.stop_time:g} s, "
                 f"communication step {experiment.step_size:g} s.</p>")
    parts.append("<h2>Parameters</h2><table><tr><th>name</th><th>type</th><th>unit</th><th>default</th>"
                 "<th>allowed</th><th>variability</th><th>meaning</th></tr>")
    for p in block_class.parameters:
        parts.append(_row([p.name, p.type_name, p.unit, p.default, p.range_text(),
                           "tunable" if p.tunable else "fixed", p.description]))
    parts.append("</table><h2>Inputs</h2><table><tr><th>name</th><th>type</th><th>unit</th><th>start</th>"
                 "<th>meaning</th></tr>")
    for i in block_class.inputs:
        parts.append(_row([i.name, i.type_name, i.unit, i.start, i.description]))
    parts.append("</table><h2>Outputs</h2><table><tr><th>name</th><th>type</th><th>unit</th>"
                 "<th>depends directly on</th><th>meaning</th></tr>")
    for o in block_class.outputs:
        parts.append(_row([o.name, o.type_name, o.unit, ", ".join(o.depends_on) or "(state output)",
                           o.description]))
    parts.append("</table>")
    if block_class.states:
        parts.append("<h2>Internal state</h2><p>Saved and restored by getFMUstate/setFMUstate.</p><table>"
                     "<tr><th>name</th><th>unit</th><th>meaning</th></tr>")
        for s in block_class.states:
            parts.append(_row([s.name, s.unit, s.description]))
        parts.append("</table>")
    parts.append("<h2>Step semantics</h2><p>After doStep(t, h) every output refers to t + h. State outputs "
                 "do not depend on the current inputs; direct-feedthrough outputs are evaluated when read, "
                 "from the inputs set last. Internal states advance in doStep using the inputs valid at t.</p>")
    parts.append("<h2>Requirements on the importing machine</h2><p>This FMU was made with PythonFMU: it runs "
                 "Python code in the importer's process. It needs CPython of the version that built it, "
                 "with numpy and scipy installed; a non-Python host on Linux must preload libpython "
                 "(LD_PRELOAD=libpython3.X.so).</p>")
    del block
    parts.append("</body></html>")
    return "\n".join(parts)


def write_documentation(folder: Path, block_class: type[Block], fmu_name: str) -> Path:
    """Write ``index.html`` for ``block_class`` into ``folder`` and return its path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "index.html"
    path.write_text(block_documentation_html(block_class, fmu_name), encoding="utf-8")
    return path


def write_documentation_files(block_class: type[Block], fmu_name: str) -> dict:
    """The documentation folder's files as {relative name: bytes} (``index.html``)."""
    return {"index.html": block_documentation_html(block_class, fmu_name).encode("utf-8")}
