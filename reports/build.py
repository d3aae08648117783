"""Build the dither design document: ``python -m reports.build`` (``make report``).

The document reproduces what Gawronski and Parvin (1997) showed for the Green Bank
Telescope and adds what the paper could not: the predicted limit cycle, the dither chosen
without a sweep, and every prediction checked against the reference simulator. Each of
its sections is a function of a :class:`reports.context.Context` (the model and the results
computed from it, lazily and cached on disk) returning typst markup and figures; the
equations come from the sympy expressions of ``theory/`` through
:mod:`reports.typstmath`.

A section whose inputs are unavailable raises :class:`ReportError`; the build then fails
with a message naming the section and what is missing, and leaves no PDF. Only with
``--allow-missing`` (for development) does it replace such sections by a notice and
mark every page of the document as incomplete.

The PDF is written atomically: the stale file of the same name is removed when a build
starts (so that a failed build never leaves an older document looking current), the new
one is compiled to a temporary file and renamed into place only when every section and
figure succeeded.

Usage::

    python -m reports.build [--config model.toml] [--out DIR] [--rate 0.3mdeg/s]
                            [--quick] [--no-cache] [--max-memory SIZE] [--max-time T]
                            [--allow-missing]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import re
import shutil
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from reports import error_budget, friction_model, sections
from reports.cache import ROOT, code_identity
from reports.context import DEFAULT_OUT, HERE, LC_SAMPLES, PAPER, Context, Options, git_commit
from reports.estimate import DOCUMENT_MAX_TIME, check_document_time
from reports.figcache import figure_svg, render_svg
from reports.markup import ReportError, esc
from toolkit.core.files import check_output_path
from toolkit.core.resources import ResourceLimitError, parse_bytes
from toolkit.core.units import MDEG, parse_quantity
from toolkit.errors import ParameterError
from toolkit.models.schema import GBT_TOML
from toolkit.models.size import check_model_memory, check_model_time

__all__ = ["PDF_NAME", "BUILT_IN_STEM", "slug", "document_stem", "rate_tag", "document_name",
           "remove_outputs",
           "SECTIONS", "SECTION_TITLES", "BuildResult", "build", "main"]

#: The document of the built-in GBT-like model at the default rate keeps this stable
#: name; a model of the user's is written to ``<slug of its name>.pdf`` beside it
#: (:func:`document_stem`), another rate or a quick build adds its tag
#: (:func:`document_name`: ``dither-design_1mdeg-s.pdf``, ``70m-azimuth_0.2mdeg-s_quick.pdf``).
PDF_NAME = "dither-design.pdf"
BUILT_IN_STEM = "dither-design"

#: the longest slug kept whole in a document's name (a longer one is cut and hashed)
_MAX_SLUG = 80
#: the end of a hashed stem: ``-`` and 8 hexadecimal digits of the name's SHA-256
_HASHED = r"-[0-9a-f]{8}\Z"


def slug(text: str) -> str:
    """``"70-m Azimuth (site B)"`` -> ``"70-m-azimuth-site-b"``: lower case, runs of
    anything but letters, digits, ``.`` and ``-`` as one ``-``.

    Parameters
    ----------
    text : str
        The name.

    Returns
    -------
    str
        The slug (``"axis"`` for a name of none of those characters).
    """
    import re

    s = re.sub(r"[^a-z0-9.\-]+", "-", str(text).lower()).strip("-.")
    return s or "axis"


def _toml_name(path) -> str | None:
    """The ``name`` of an axis file, read without building the model (None when the
    file cannot be read or names nothing)."""
    import tomllib

    try:
        with open(path, "rb") as fh:
            name = tomllib.load(fh).get("name")
    except (OSError, ValueError):
        return None
    return name if isinstance(name, str) and name.strip() else None


def document_stem(config, model=None) -> str:
    """The file name (without suffix) of the document: ``dither-design`` for the
    built-in model, else the slug of the model's name (its ``name``, which defaults to
    the file's stem); a configuration that cannot be loaded is named by its file's
    ``name`` entry or stem, so that a failed build removes only its own document.

    Two different names never give the same stem: a name that is its own slug
    (``"70m-azimuth"``) is the stem as it is; any other (``"70-m azimuth"``, ``".."``, a
    name in other scripts, a name longer than 80 characters, ``"dither-design"`` itself,
    a name that ends like a hashed stem or in ``.failed``/``.figures``) gets its slug, cut
    to 80 characters, plus ``-`` and the first 8 hexadecimal digits of the SHA-256 of the
    exact name (``"70-m-azimuth-a78e0e7a"``; ``"axis-..."`` when nothing of it is left).

    Parameters
    ----------
    config : path or None
        The model's parameter file (None: the built-in model).
    model : toolkit.models.telescope.TelescopeModel, optional
        The model built from it, when it could be built.

    Returns
    -------
    str
        The stem.

    See Also
    --------
    remove_outputs
    """
    if config is None:
        return BUILT_IN_STEM
    name = getattr(model, "name", None) if model is not None else None
    return _unique_stem(str(name or _toml_name(config) or Path(config).stem))


def rate_tag(rate) -> str:
    """The part of a document's file name that names its tracking rate: ``""`` at the
    default rate (0.3 mdeg/s, to 1e-9), else ``"_<rate>mdeg-s"`` with the fewest
    significant digits (3 to 17) that give the rate back to 1e-9 (``"_0.2mdeg-s"``,
    ``"_1.25mdeg-s"``, ``"_1e-05mdeg-s"``). Axis stems never hold ``_`` (:func:`slug`),
    so a stem and its tags are read apart unambiguously.

    Parameters
    ----------
    rate : float or None
        The azimuth tracking rate, rad/s (None: the default).

    Returns
    -------
    str
        The tag.
    """
    import math

    if rate is None or math.isclose(rate, PAPER["rate"], rel_tol=1e-9):
        return ""
    r = float(rate) / MDEG
    for digits in range(3, 18):
        text = f"{r:.{digits}g}"
        if math.isclose(float(text), r, rel_tol=1e-9):
            break
    return "_" + text.replace("+", "") + "mdeg-s"


def document_name(config, model=None, *, rate=None, quick=False) -> str:
    """The file name (without suffix) of a document: the axis's stem
    (:func:`document_stem`), then its rate (:func:`rate_tag`, nothing at the default
    0.3 mdeg/s), then ``_quick`` for a quick build (shortened runs): every option that
    changes the content is in the name, so no two documents replace each other.
    ``dither-design`` is the built-in model's at the default rate; ``70m-azimuth_0.2mdeg-s``
    the axis ``70m-azimuth`` at 0.2 mdeg/s.

    Parameters
    ----------
    config : path or None
        The model's parameter file (None: the built-in model).
    model : toolkit.models.telescope.TelescopeModel, optional
        The model built from it, when it could be built.
    rate : float, optional
        The azimuth tracking rate, rad/s (default 0.3 mdeg/s).
    quick : bool
        Whether the build is quick (``--quick``).

    Returns
    -------
    str
        The name.

    See Also
    --------
    document_stem, rate_tag
    """
    return document_stem(config, model) + rate_tag(rate) + ("_quick" if quick else "")


def _unique_stem(name: str) -> str:
    """The stem of :func:`document_stem` for an axis named ``name``: one to one."""
    import hashlib
    import re

    stem = slug(name)
    if (stem == name and len(stem) <= _MAX_SLUG and stem != BUILT_IN_STEM
            and not re.search(_HASHED, stem) and not stem.endswith((".failed", ".figures"))):
        return stem  # the name itself: no other name has this stem
    stem = stem[:_MAX_SLUG].rstrip("-.") or "axis"
    digest = hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    return f"{stem}-{digest}"


def remove_outputs(out: Path, stem: str) -> None:
    """Remove the PDF and typst sources of an earlier build under the final names, so
    that a failed build never leaves an older document looking current.

    Parameters
    ----------
    out : pathlib.Path
        The output folder.
    stem : str
        The document's stem (:func:`document_stem`).
    """
    for name in (f"{stem}.pdf", f"{stem}.typ", f"{stem}.failed.typ"):
        (Path(out) / name).unlink(missing_ok=True)


#: The sections in order: (number, title, the function that writes it).
SECTIONS = [
    ("1", "Summary", sections.summary),
    ("2", "The model", sections.model),
    ("3", "Friction", sections.friction),
    ("4", "Without dither", sections.without_dither),
    ("5", "Theory", sections.theory),
    ("6", "Dither design", sections.dither_design),
    ("7", "Validation", sections.validation),
    ("8", "Errata, assumptions and reproducibility", sections.reproducibility),
    ("9", "Friction model", friction_model.friction_model),
    ("10", "Error budget", error_budget.error_budget_section),
]
SECTION_TITLES = [title for _, title, _ in SECTIONS]


def _sections():
    """The sections to write (a function, so that a test can substitute its own)."""
    return SECTIONS


# ---------------------------------------------------------------------------------------
# the build
# ---------------------------------------------------------------------------------------
def _save_figure(fig, path: Path, cache=None) -> None:
    """Write a figure's SVG: drawn now, or the one an earlier build drew from the same
    data with the same code (:func:`reports.figcache.figure_svg`) when ``cache`` holds it."""
    if cache is None:
        path.write_bytes(render_svg(fig))
        return
    path.write_bytes(figure_svg(path.stem, fig, cache=cache))


@dataclass
class BuildResult:
    """What a build wrote: the PDF, its time, the cache use, the sections missing
    (only with ``allow_missing``) and the step timings.

    Parameters
    ----------
    path : pathlib.Path
        The PDF written.
    seconds : float
        The build's time, s.
    cache_hits, cache_misses : int
        Results read from the cache, and computed.
    missing : list of str
        The sections missing, each with its reason (only with ``allow_missing``).
    timings : list of (str, float)
        Each step's label and time, s.
    """

    path: Path
    seconds: float
    cache_hits: int
    cache_misses: int
    missing: list
    timings: list


def build(opts: Options, progress: Callable[[str], None] = print) -> BuildResult:
    """Build the PDF ``opts.out / (document_name + ".pdf")`` (:func:`document_name`: the
    axis, its rate and ``_quick`` for a quick build; :func:`main` prints its path last). Raises
    :class:`ReportError` naming what failed; then neither that PDF nor an earlier
    build's typst source exists under the final names (the source of a failed
    typesetting is kept as ``<stem>.failed.typ``). Other axes' documents are left.
    ``opts.out`` is never inside the distribution's packages (their output folder
    ``reports/out`` excepted: :func:`toolkit.core.files.check_output_path`).

    Parameters
    ----------
    opts : reports.context.Options
        The options of the build.
    progress : callable
        Called with a line of progress for each step.

    Returns
    -------
    BuildResult
        What the build wrote.

    See Also
    --------
    main : the command line of it.
    """
    import typst  # noqa: F401 - lazy, and checked before any work: _typeset uses it

    t_start = time.perf_counter()
    out = check_output_path(opts.out, parameter="out")
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(opts, progress)
    stem = _open(ctx, out, progress)
    target = out / f"{stem}.pdf"
    figdir = out / ("figures" if stem == BUILT_IN_STEM else f"{stem}.figures")
    shutil.rmtree(figdir, ignore_errors=True)
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=out))
    try:
        bodies, missing = _write_sections(ctx, work, progress)
        shutil.copy(HERE / "template.typ", work / "template.typ")
        (work / "main.typ").write_text(_main_typ(ctx, bodies, missing))
        _typeset(work, out, stem, figdir, target, progress)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    total = time.perf_counter() - t_start
    progress(f"wrote {target} in {total:.1f} s (cache: {ctx.cache.hits} hits, "
             f"{ctx.cache.misses} computed"
             + (f"; not cacheable: {', '.join(ctx.cache.unstorable)})" if ctx.cache.unstorable
                else ")"))
    return BuildResult(target, total, ctx.cache.hits, ctx.cache.misses, missing, ctx.timings)


def _open(ctx, out: Path, progress) -> str:
    """Build the model (a broken configuration fails first, naming the file and key)
    and check the memory of the document's runs; returns the document's file stem,
    whose earlier outputs are removed."""
    opts = ctx.opts
    progress(f"[0/{len(_sections())}] model")
    try:
        _ = ctx.model  # a broken configuration fails first, naming the file and key
    except Exception as exc:
        remove_outputs(out, document_name(opts.config, rate=opts.rate, quick=opts.quick))
        if isinstance(exc, ReportError):
            raise
        raise ReportError(f"model: {type(exc).__name__}: {exc}") from None
    stem = document_name(opts.config, ctx.model, rate=opts.rate, quick=opts.quick)
    remove_outputs(out, stem)  # a failed build must not leave the old one looking current
    try:  # before any simulation: a ResourceLimitError is bad input
        ctx.check_memory()
        _, line = check_document_time(ctx, max_time=opts.max_time)
        progress(f"  {line}")
    except ResourceLimitError:
        raise
    except Exception:  # noqa: S110 - the sections report their own failures, named
        pass
    return stem


class _MissingFigure(ReportError):
    """A section that names a figure it did not make: a bug, never a notice."""


def _write_sections(ctx, work: Path, progress) -> tuple[list, list]:
    """Write every section (its markup, its figures as SVG in ``work``); returns the
    markup of each and the sections missing (only with ``allow_missing``)."""
    opts = ctx.opts
    bodies, missing = [], []
    for number, title, fn in _sections():
        progress(f"[{number}/{len(SECTIONS)}] {title}")
        try:
            sec = fn(ctx)
            for name, fig in sec.figures.items():
                if fig is None:
                    raise _MissingFigure(f"section {number} ({title}): figure {name} is "
                                         "missing")
                # drawn here unless the cache holds it (a failed drawing is the section's)
                _save_figure(fig, work / f"{name}.svg", ctx.cache)
        except _MissingFigure:
            raise
        except Exception as exc:  # any failure of a section fails the build, named
            if isinstance(exc, ReportError):
                msg = f"section {number} ({title}): {exc}"
            else:
                where = traceback.extract_tb(exc.__traceback__)[-1]
                msg = (f"section {number} ({title}): {type(exc).__name__}: {exc} "
                       f"(at {Path(where.filename).name}:{where.lineno})")
            if not opts.allow_missing:
                raise ReportError(msg) from None
            missing.append(msg)
            progress(f"  NOT AVAILABLE: {msg}")
            bodies.append(f"= {title}\n\n#block(fill: red.lighten(85%), inset: 8pt, "
                          f"width: 100%)[*Not yet available.* {esc(msg)}]\n")
            continue
        # no place.flush() before the next section: a float that does not fit the
        # rest of a page then lets the next section's text fill it (the page checks
        # of tests/report_layout.py), at the cost of a figure following its section
        bodies.append(f"= {sec.title}\n\n{sec.body}\n")
    return bodies, missing


def _main_typ(ctx, bodies: list, missing: list) -> str:
    """The typst source of the document: the template's header and the sections."""
    opts = ctx.opts
    draft = None
    if missing:
        draft = (f"{len(missing)} of {len(_sections())} sections are missing (built with "
                 "--allow-missing); this is not a design document.")
    elif opts.quick:
        draft = ("Quick build (shortened runs and sweeps, --quick): numbers are not for "
                 "design.")
    meta = [esc(x) for x in _meta(ctx)]
    bodies = [_KEEP_SEMICOLON.sub(r"\1\\;", b) for b in _in_axis_words(ctx, bodies)]
    main = (
        '#import "template.typ": report, keybox\n'
        f'#show: report.with(title: [Dither design for low-rate tracking], '
        f'subtitle: [{esc(_subtitle(ctx))}], '
        f'meta: ({", ".join(f"[{m}]" for m in meta)},), '
        f'draft: {"none" if draft is None else "[" + esc(draft) + "]"}, '
        f'mark: "{"INCOMPLETE" if missing else "QUICK BUILD"}")\n\n'
        + "\n".join(bodies))
    return main


#: a number with its unit (:func:`reports.markup.num`'s ``#box[...]``) right before a
#: semicolon: Typst takes that semicolon for the end of the embedded expression and drops
#: it, so it is escaped
_KEEP_SEMICOLON = re.compile(r"(#box\[[^\[\]]*\]);")


#: for an elevation axis, the words of the sections written for an azimuth's wheels
#: (the friction body of an elevation axis is its structure on the bearings)
_ELEVATION_WORDS = (("wheels", "bearings"), ("Wheels", "Bearings"), ("wheel", "bearing"),
                    ("Wheel", "Bearing"), ("azimuth rate", "elevation rate"))


def _in_axis_words(ctx, bodies: list) -> list:
    """The sections in the words of the model's axis: unchanged for an azimuth; for an
    elevation axis every section, but for the errata of the paper (on its own azimuth
    axis), reads bearing for wheel."""
    try:
        if ctx.axis != "elevation":
            return bodies
    except ReportError:  # no model: the sections say so already
        return bodies
    errata = "= Errata, assumptions and reproducibility\n"
    out = []
    for body in bodies:
        kept = ""
        if body.startswith(errata):  # the paper's errata as they are; the rest is ours
            kept, sep, body = body.partition("*Assumptions.*")
            kept += sep
        for old, new in _ELEVATION_WORDS:
            body = body.replace(old, new)
        out.append(kept + body)
    return out


def _typeset(work: Path, out: Path, stem: str, figdir: Path, target: Path,
             progress) -> None:
    """Compile ``work/main.typ`` to the PDF ``target``, with the figures and the source
    beside it; a failed typesetting keeps the source as ``<stem>.failed.typ``."""
    import typst  # lazy: imported by build() already

    progress("typesetting")
    tmp_pdf = work / f"{stem}.pdf"
    try:
        # typst's embedded fonts only, so the document looks the same on every machine
        typst.compile(str(work / "main.typ"), output=str(tmp_pdf), root=str(work),
                      ignore_system_fonts=True)
    except Exception as exc:  # typst.TypstError carries the diagnostic
        detail = getattr(exc, "diagnostic", "") or str(exc)
        shutil.copy(work / "main.typ", out / f"{stem}.failed.typ")
        raise ReportError(f"typesetting failed: {detail} (source kept in "
                          f"{out / (stem + '.failed.typ')})") from None
    if not tmp_pdf.exists() or tmp_pdf.stat().st_size == 0:
        raise ReportError("typesetting produced no PDF")
    # the figures (SVG) and the typst source beside the PDF, for reuse and review
    shutil.rmtree(figdir, ignore_errors=True)
    figdir.mkdir()
    for svg in work.glob("*.svg"):
        shutil.copy(svg, figdir / svg.name)
    shutil.copy(work / "main.typ", out / f"{stem}.typ")
    os.replace(tmp_pdf, target)


def _subtitle(ctx) -> str:
    try:
        name = getattr(ctx.model, "name", None) or (
            "built-in GBT model" if ctx.opts.config is None else Path(ctx.opts.config).name)
    except ReportError:
        name = "model not available"
    try:
        axis = ctx.axis
    except ReportError:
        axis = "azimuth"
    return f"{name}, {axis} tracking at {ctx.rate / MDEG:.3g} mdeg/s"


def _meta(ctx) -> list[str]:
    commit = git_commit()
    return [f"dither-toolkit {code_identity()}",
            f"commit {commit[:12] + ('-dirty' if commit.endswith('-dirty') else '')}"
            if commit else "not in a git checkout",
            _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")]


def _parse(argv) -> Options:
    p = argparse.ArgumentParser(prog="python -m reports.build", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", type=Path, default=None,
                   help="model parameter file (TOML); default: the built-in GBT model")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help=f"output folder (default {DEFAULT_OUT.relative_to(ROOT)})")
    p.add_argument("--rate", default="0.3mdeg/s",
                   help="azimuth tracking rate with its unit (default 0.3mdeg/s)")
    p.add_argument("--quick", action="store_true",
                   help="shortened runs and sweeps (tests, drafts); marked in the document")
    p.add_argument("--no-cache", action="store_true", help="recompute every simulation")
    p.add_argument("--max-memory", type=parse_bytes, default=None, metavar="SIZE",
                   help="memory the build may take, e.g. 4GiB (default: half of what is "
                        "available); a larger build is refused before it starts")
    p.add_argument("--max-time", default=None, metavar="T",
                   help="wall time the build may take, e.g. 20min (default 1 h); its "
                        "estimate is printed before the first run, and a longer build is "
                        "refused")
    p.add_argument("--allow-missing", action="store_true",
                   help="development only: write unavailable sections as notices and mark "
                        "the document incomplete instead of failing")
    a = p.parse_args(argv)
    try:  # never inside the packages (their output folder reports/out excepted)
        check_output_path(a.out, parameter="--out")
    except ParameterError as exc:
        _usage(str(exc))
    if a.out.exists() and not a.out.is_dir():
        _usage(f"--out: {str(a.out)!r} exists and is not a folder")
    base = a.out
    while not base.exists() and base != base.parent:
        base = base.parent
    if not os.access(base, os.W_OK):
        _usage(f"--out: folder {str(base)!r} is not writable")
    try:
        rate = parse_quantity(a.rate, "rate", name="--rate")
    except ValueError as exc:
        _usage(str(exc))
    if rate <= 0:
        _usage(f"--rate must be > 0, got {a.rate!r}")
    if a.config is not None and not a.config.is_file():
        if a.out.is_dir():
            remove_outputs(a.out, document_name(a.config, rate=rate, quick=a.quick))
        _usage(f"--config: no such file {str(a.config)!r}")
    max_time = None
    if a.max_time is not None:
        try:
            max_time = parse_quantity(a.max_time, "time", name="--max-time")
        except ValueError as exc:
            _usage(str(exc))
        if not max_time > 0:
            _usage(f"--max-time must be > 0, got {a.max_time!r}")
    try:  # before the model is built: its size grows with its structural modes
        check_model_memory(a.config or GBT_TOML, max_memory=a.max_memory, samples=LC_SAMPLES,
                           what="the design document")
        if a.config is not None:  # the design alone, before the runs are known
            check_model_time(a.config, command="select", max_time=max_time,
                             what="the design document's dither design",
                             default=DOCUMENT_MAX_TIME)
    except ResourceLimitError as exc:
        _usage(f"{_LIMIT_OPTIONS.get(exc.parameter, '--max-memory')}: {exc}")
    return Options(config=a.config, out=a.out, rate=rate, quick=a.quick,
                   cache=not a.no_cache, allow_missing=a.allow_missing,
                   max_memory=a.max_memory, max_time=max_time)


#: the option a refusal of a resource limit names, by its ``parameter``
_LIMIT_OPTIONS = {"max_memory": "--max-memory", "max_time": "--max-time", "config": "--config"}


def _usage(message: str):
    """Bad input: one line on stderr, exit status 2."""
    sys.stderr.write(f"python -m reports.build: error: {' '.join(str(message).split())}\n")
    raise SystemExit(2)


def main(argv=None) -> int:
    """The entry point of ``python -m reports.build`` (``make report``, ``dither report``).

    Parameters
    ----------
    argv : list of str, optional
        The command line without the program (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 (the PDF written), 1 (the build failed); bad input exits
        with status 2 (``SystemExit``), one line on stderr.

    See Also
    --------
    build
    """
    opts = _parse(sys.argv[1:] if argv is None else argv)
    print(f"building the dither design document in {opts.out}", flush=True)
    try:
        result = build(opts, progress=lambda s: print(s, flush=True))
    except ReportError as exc:
        stem = document_name(opts.config, rate=opts.rate, quick=opts.quick)
        print(f"report build FAILED: {exc}\nno PDF written ({Path(opts.out) / stem}.pdf and "
              "its source removed, if any)", file=sys.stderr)
        return 1
    except ResourceLimitError as exc:  # refused before any simulation: bad input
        _usage(f"{_LIMIT_OPTIONS.get(exc.parameter, '--max-memory')}: {exc}")
    except OSError as exc:  # the output folder refused a write
        _usage(f"--out {opts.out}: cannot write: {exc.strerror or exc}")
    shown = result.path.resolve()
    try:  # relative to where the command ran (reports/out/... for make report)
        shown = shown.relative_to(Path.cwd().resolve())
    except ValueError:
        pass
    print(f"document: {shown}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
