"""The papers' validation report: run each section (nominal, acquisition, goliat, wheel_failure, faults),
put the paper's number next to ours and write docs/validation.md, its prose from the Markdown
templates in templates/ and its figures in docs/validation/.

    python -m orchestration.validation                  # the full set (make validate)
    python -m orchestration.validation --runs 10        # a smaller acquisition campaign
    python -m orchestration.validation --reuse          # rebuild the report from earlier runs
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path
from string import Template

from orchestration.validation import acquisition, faults, goliat, nominal, wheel_failure
from orchestration.validation.runs import DOCS

TEMPLATES = Path(__file__).resolve().parent / "templates"
SECTIONS = {"nominal": nominal, "acquisition": acquisition, "goliat": goliat, "wheel_failure": wheel_failure,
            "faults": faults}
HEADER = ("| item | paper | ours | margin | met |", "|---|---|---|---|---|")


def template(key: str) -> Template:
    return Template((TEMPLATES / f"{key}.md").read_text())


def title(key: str) -> str:
    return template(key).template.splitlines()[0].removeprefix("## ")


def write_report(sections: dict, meta: dict) -> Path:
    summary = [HEADER[0] + " reproduce |", HEADER[1] + "---|"]
    summary += [_cells(r.item, r.paper, r.ours, r.margin, _ok(r.ok), f"`{r.command}`")
                for rows, _figs in sections.values() for r in rows]
    parts = []
    for key, (rows, figs) in sections.items():
        table = "\n".join([*HEADER, *(_cells(r.item, r.paper, r.ours, r.margin, _ok(r.ok)) for r in rows)])
        figures = "\n\n".join(f"![{caption}]({path})\n\n*{caption}*" for caption, path in figs)
        parts.append(template(key).substitute(table=table, figures=figures).rstrip())
    wall = ("report rebuilt from the runs already in out/validation (`--reuse`)." if meta["reuse"]
            else f"{meta['wall_min']:.0f} min of wall time.")
    text = template("page").substitute(date=meta["date"], scope=meta["scope"], wall=wall,
                                       summary="\n".join(summary), sections="\n\n".join(parts))
    path = DOCS / "validation.md"
    path.write_text(text.rstrip() + "\n")
    return path


def _cells(*cells) -> str:
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def _ok(ok):
    return "-" if ok is None else ("yes" if ok else "**no**")


def add_arguments(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    ap.add_argument("--only", action="append", choices=list(SECTIONS), help="run only these sections")
    ap.add_argument("--reuse", action="store_true", help="reuse complete runs in out/validation")
    ap.add_argument("--runs", type=int, default=50, help="acquisition campaign runs (0: none)")
    ap.add_argument("--nominal-runs", type=int, default=100, help="nominal campaign runs, before and after (0: none)")
    ap.add_argument("--workers", type=int, default=2, help="campaign worker processes")
    ap.add_argument("--goliat-random", type=int, default=20, help="random Goliat attitudes")
    ap.add_argument("--false-alarm-runs", type=int, default=50, help="nominal campaign runs counting false alarms")
    return ap


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m orchestration.validation",
                                 description="Validation against the source papers.")
    return validate(add_arguments(ap).parse_args(argv))


def validate(args) -> int:
    t0 = time.perf_counter()
    chosen = args.only or list(SECTIONS)
    options = {"acquisition": {"runs": args.runs, "workers": args.workers},
               "nominal": {"runs": args.nominal_runs, "workers": args.workers},
               "goliat": {"n_random": args.goliat_random},
               "faults": {"runs": args.false_alarm_runs, "workers": args.workers}}
    sections = {}
    for key, section in SECTIONS.items():
        if key in chosen:
            print(title(key), flush=True)
            sections[key] = section.validate(reuse=args.reuse, **options.get(key, {}))
    scope = (f"acquisition campaign {args.runs} runs" if "acquisition" in chosen else "no acquisition campaign") + \
        (f", {args.goliat_random} random Goliat attitudes" if "goliat" in chosen else "")
    meta = {"date": time.strftime("%Y-%m-%d"), "wall_min": (time.perf_counter() - t0) / 60.0,
            "scope": scope, "reuse": args.reuse}
    path = write_report(sections, meta)
    print(f"wrote {path}")
    return 0
