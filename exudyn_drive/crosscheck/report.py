"""The head of a validation report: title, operating point, overall verdict and the table of checks."""
from __future__ import annotations


def report_head(report: dict, title: str, columns: tuple[str, str]) -> list[str]:
    """Markdown lines: ``title`` with the data set, the operating point and step, PASS/FAIL, one row per check
    (``columns``: the headers of its name and its value)."""
    op = report["operating_point"]
    lines = [f"# {title} ({report['parameters']} data)", "",
             f"s0 = {op['s0']:g}, v = {op['speed_kmh']:g} km/h, h = {report['h']:g} s, t_end = {report['t_end']:g} s. "
             f"Overall: {'PASS' if report['passed'] else 'FAIL'}", "",
             f"| {columns[0]} | {columns[1]} | tolerance | pass | gates |", "|---|---|---|---|---|"]
    for c in report["checks"]:
        lines.append(f"| {c['quantity']} | {c['max_rel_diff']:.3e} | {c['tolerance']:.1e} | "
                     f"{'yes' if c['pass'] else 'NO'} | {'yes' if c['gates'] else 'no'} |")
    return lines
