"""A report folder: report.md (tables, figures), report.json (every number), PNG plots; tables echo to the terminal."""

from __future__ import annotations

import json
import math
import os

import numpy as np


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else (None if math.isnan(f) else ("inf" if f > 0 else "-inf"))
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, complex):
        return {"re": _jsonable(v.real), "im": _jsonable(v.imag)}
    if isinstance(v, np.complexfloating):
        return _jsonable(complex(v))
    return v


def fmt(v, digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(f):
        return "-"
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    if f != 0 and (abs(f) >= 1e5 or abs(f) < 1e-3):
        return f"{f:.{digits - 1}e}"
    return f"{f:.{digits + 1}g}"


def fmt_complex(c, digits: int = 3) -> str:
    c = complex(c)
    if abs(c.imag) < 1e-9 * max(1.0, abs(c.real)):
        return fmt(c.real, digits)
    return f"{fmt(c.real, digits)}{'+' if c.imag >= 0 else '-'}{fmt(abs(c.imag), digits)}j"


class Report:
    def __init__(self, directory: str, title: str, echo: bool = True):
        self.dir = directory
        os.makedirs(directory, exist_ok=True)
        self.title = title
        self.md = [f"# {title}", ""]
        self.data: dict = {}
        self.echo = echo
        if echo:
            print(title)

    def text(self, s: str) -> None:
        self.md += [s, ""]
        if self.echo:
            print(s)

    def table(self, title: str, headers: list, rows: list) -> None:
        cells = [[fmt(c) for c in r] for r in rows]
        self.md += [f"### {title}", "", "| " + " | ".join(headers) + " |",
                    "| " + " | ".join("---" for _ in headers) + " |"]
        self.md += ["| " + " | ".join(r) + " |" for r in cells]
        self.md.append("")
        if self.echo:
            widths = [max(len(str(h)), *(len(r[i]) for r in cells)) if cells else len(str(h)) for i, h in enumerate(headers)]
            print(f"\n{title}")
            print("  ".join(str(h).ljust(w) for h, w in zip(headers, widths)))
            print("  ".join("-" * w for w in widths))
            for r in cells:
                print("  ".join(c.ljust(w) for c, w in zip(r, widths)))

    def figure(self, fig, name: str, caption: str = "") -> str:
        path = os.path.join(self.dir, name)
        fig.savefig(path, dpi=110, bbox_inches="tight")
        import matplotlib.pyplot as plt

        plt.close(fig)
        self.md += [f"![{caption or name}]({name})", ""]
        return path

    def write(self) -> str:
        md_path = os.path.join(self.dir, "report.md")
        with open(md_path, "w", encoding="utf-8") as f:
            f.write("\n".join(self.md).rstrip() + "\n")
        with open(os.path.join(self.dir, "report.json"), "w", encoding="utf-8") as f:
            json.dump(_jsonable(self.data), f, indent=1, sort_keys=True)
        if self.echo:
            print(f"\nreport: {md_path} (+ report.json, PNG plots)")
        return md_path


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
