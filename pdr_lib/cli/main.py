"""The ``pdr`` command line (also ``python -m pdr_lib``).

Bad input exits with status 2 and one line on stderr saying what is wrong and where — never a
traceback. Repairs made while reading (see :mod:`pdr_lib.io.recording`) are reported on stderr.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import importlib
import json
import os
import pkgutil
import re
import sys
import warnings
from pathlib import Path

from pdr_lib import __version__
from pdr_lib.cli import commands


class InputError(Exception):
    """A user-facing problem with the input or options (exit status 2)."""


class PdrArgumentParser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) and ``-1e-3`` read as a number, not an option."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse's own pattern misses exponents: '--declination -1e-3' was "expected one argument".
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message):
        print(f"pdr: error: {' '.join(message.split())} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """Every option's help ends with its default, unless it has none or already states it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (not action.option_strings or action.nargs == 0  # flags: on when given
                or action.default in (None, argparse.SUPPRESS) or "default" in text.lower()):
            return text
        default = action.default
        shown = " ".join(str(v) for v in default) if isinstance(default, (list, tuple)) else "%(default)s"
        return f"{text} (default: {shown})"


def check_output_path(path, option: str, make_folder: bool = False) -> None:
    """An output file's directory must exist, unless the command makes it (``make_folder``), and the
    path must not be a directory (one clear line instead of a failed write later)."""
    if path is None:
        return
    if not str(path).strip():
        raise InputError(f"{option}: expected a file name, got ''")
    parent = Path(path).parent
    if not make_folder and not parent.is_dir():
        raise InputError(f"{option} {path}: directory {parent} does not exist")
    if Path(path).is_dir():  # (a recorder wrote OUT.json beside it before failing on OUT)
        raise InputError(f"{option} {path}: is a directory, not a file name")


#: Files of an export folder compared by inode with an existing output, at most (a phone app's export
#: holds 1–5 in tests/samples; the search for a hard link stays bounded whatever folder is named).
EXPORT_FILES_LOOKED_AT = 10_000
#: Why a path that is read can never be a path that is written (the end of every such refusal).
NEVER_REPLACED = "an output never replaces an input: name another file"


def check_outputs(outputs, inputs=(), exports=(), make_folders: bool = False) -> None:
    """Refuse, in one line, an output that would replace a file the command reads, before any work.

    ``outputs`` are (option, path) pairs (path None: not given), each also checked by
    :func:`check_output_path`; ``inputs`` are (what, path) pairs of the files read
    (:func:`recording_inputs` gives a recording's CSV, sidecar and truth); ``exports`` are folders
    (or files) whose every file is an input (``pdr import``). Two paths are one file when they
    resolve to the same path (symlinks followed) or, both existing, have the same inode (a hard
    link). Two outputs that are one file are refused too (one would be lost). ``make_folders``: the
    command makes a missing output folder (``pdr import``, ``pdr simulate``)."""
    outputs = [(option, path) for option, path in outputs if path is not None]
    for option, path in outputs:
        check_output_path(path, option, make_folders)
    outputs = [(option, Path(path)) for option, path in outputs]
    for i, (option, path) in enumerate(outputs):
        for other_option, other in outputs[:i]:
            if _same_file(path, other):
                raise InputError(f"{other_option} {other} and {option} {path} are the same file:"
                                 " name two files")
        for what, source in inputs:
            if source is not None and str(source).strip() and _same_file(path, source):
                named = "" if str(source) == str(path) or what.endswith(str(source)) else f" ({source})"
                raise InputError(f"{option} {path}: is {what}{named}; {NEVER_REPLACED}")
        for export in exports:
            if _same_file(path, export):
                raise InputError(f"{option} {path}: is the export {export}; {NEVER_REPLACED}")
            if _inside(path, Path(export)):
                raise InputError(f"{option} {path}: is inside the export {export} (every file of it is read);"
                                 f" {NEVER_REPLACED}")


def recording_inputs(*paths) -> list[tuple[str, Path]]:
    """(what, path) for :func:`check_outputs` of each recording a command reads: the CSV, its sidecar
    and its truth (``NAME.truth.csv``, which ``pdr simulate`` writes and ``pdr track --plot`` draws)."""
    from pdr_lib.io.recording import truth_path_file
    from pdr_lib.io.sidecar import sidecar_path

    pairs = []
    for path in paths:
        if path is not None and str(path).strip():
            pairs += [(f"the recording {path}", Path(path)), (f"the sidecar of {path}", sidecar_path(path)),
                      (f"the truth of {path}", truth_path_file(path))]
    return pairs


def recording_outputs(option: str, path, truth: bool = False) -> list[tuple[str, Path]]:
    """(option, path) for :func:`check_outputs` of a recording a command writes: the CSV, its sidecar
    and, with ``truth``, its ``NAME.truth.csv`` (``pdr simulate``)."""
    from pdr_lib.io.recording import truth_path_file
    from pdr_lib.io.sidecar import sidecar_path

    if path is None:
        return []
    pairs = [(option, Path(path)), (f"{option}'s sidecar", sidecar_path(path))]
    return pairs + ([(f"{option}'s truth", truth_path_file(path))] if truth else [])


def check_figure_output(path, option: str) -> None:
    """A figure output's extension names a format matplotlib can write here (before any work)."""
    if path is None:
        return
    from pdr_lib.plots.style import figure_format

    try:
        figure_format(path)
    except ValueError as error:
        raise InputError(f"{option} {path}: {error}") from None


def check_new_recording(path, force: bool, option: str = "--out") -> None:
    """A recording the devices are about to fill (``pdr record``, ``pdr live``): ``NAME.csv``, so
    that its sidecar ``NAME.json`` (written first) is another file, and neither existing unless
    ``--force`` (a recording started by mistake would replace a walk, or a profile named NAME.json,
    before its first row)."""
    from pdr_lib.io.sidecar import sidecar_path

    path = Path(path)
    if path.suffix.lower() != ".csv":
        raise InputError(f"{option} {path}: must name a .csv file (its sidecar {sidecar_path(path).name}"
                         " is written beside it)")
    if not force:
        for existing in (path, sidecar_path(path)):
            if existing.exists() or existing.is_symlink():
                raise InputError(f"{option} {path}: {existing} exists; give --force to replace it")


def _same_file(a, b) -> bool:
    try:
        if os.path.samefile(a, b):  # both exist: one inode (a hard link, a symlink)
            return True
    except (OSError, ValueError):  # one does not exist (or a NUL in a name)
        pass
    return _resolved(a) == _resolved(b)


def _resolved(path) -> Path:
    try:
        return Path(path).resolve()
    except (OSError, RuntimeError, ValueError):  # a symlink loop: the absolute path, as written
        return Path(os.path.abspath(path))


def _inside(path: Path, folder: Path) -> bool:
    """Whether ``path`` lies in ``folder`` (resolved) or, existing, is a hard link to a file in it."""
    if not folder.is_dir():
        return False
    if _resolved(folder) in _resolved(path).parents:
        return True
    try:
        inode = os.stat(path)
    except OSError:
        return False
    looked = 0
    for root, _, names in os.walk(folder):
        for name in names:
            looked += 1
            if looked > EXPORT_FILES_LOOKED_AT:  # an export is a few files; a home folder is not one
                return False
            with contextlib.suppress(OSError):
                if os.path.samestat(inode, os.stat(os.path.join(root, name))):
                    return True
    return False


def _command_modules() -> dict[str, tuple[str, str, str]]:
    """Command modules without importing them: module → (NAME, HELP) read from the source's literals,
    so ``pdr --help`` starts without loading numpy, pandas or scipy."""
    found = {}
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):  # helpers of a command, not commands
            continue
        constants = {}
        try:
            tree = ast.parse(Path(commands.__path__[0], f"{info.name}.py").read_text(encoding="utf-8"))
            for node in tree.body:
                if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                        and isinstance(node.targets[0], ast.Name) and node.targets[0].id in ("NAME", "HELP"):
                    constants[node.targets[0].id] = ast.literal_eval(node.value)
        except (OSError, SyntaxError, ValueError):
            constants = {}
        if {"NAME", "HELP"} <= constants.keys():
            found[info.name] = (constants["NAME"], constants["HELP"])
        else:  # not plain literals: import it to learn them
            module = importlib.import_module(f"{commands.__name__}.{info.name}")
            found[info.name] = (module.NAME, module.HELP)
    return found


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported (all of them when ``command`` is None)."""
    parser = PdrArgumentParser(prog="pdr", description="Pedestrian dead reckoning after a 2009 thesis.")
    parser.add_argument("--version", action="version", version=f"pdr {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    lazy = command is not None
    for module_name, (name, help_text) in _command_modules().items():
        sub_parser = sub.add_parser(name, help=help_text, description=help_text,
                                    formatter_class=DefaultsHelpFormatter)
        if lazy and name != command:
            continue  # never run: its options are not needed
        module = importlib.import_module(f"{commands.__name__}.{module_name}")
        module.add_arguments(sub_parser)
        sub_parser.set_defaults(run=module.run)
    return parser


def report_repairs(recording) -> None:
    for repair in recording.repairs:
        print(f"pdr: repaired {recording.path}: {repair}", file=sys.stderr)


def report_placement(recording, guess=None) -> None:
    """One stderr line when the placement a default depends on was inferred, not stated (D-0.8)."""
    from pdr_lib.steps.selection import placement_of

    line = (guess or placement_of(recording)).line()
    if line:
        print(f"pdr: {recording.path}: {line}", file=sys.stderr)


def print_json(obj) -> None:
    """``obj`` as one line of JSON; a top-level :class:`RoundedRows` value is written a block at a time.

    dumps, not dump: only the one-shot encoder is the C one (×10 on a 24 h track). The bytes are
    those of ``json.dumps`` of the whole object with the rows as lists."""
    lazy = {key: value for key, value in obj.items() if isinstance(value, RoundedRows)} \
        if isinstance(obj, dict) else {}
    marks = {key: f"@rows-{id(value)}@" for key, value in lazy.items()}
    text = json.dumps({k: marks.get(k, v) for k, v in obj.items()} if lazy else obj, indent=None,
                      allow_nan=False)
    for key, value in lazy.items():
        before, text = text.split(json.dumps(marks[key]), 1)
        sys.stdout.write(before)
        value.write_json(sys.stdout)
    sys.stdout.write(text)
    sys.stdout.write("\n")


class RoundedRows:
    """The rows of a 2-D array as :func:`rounded_rows` gives them, made a block at a time when written
    (:func:`print_json`): a day's track (155,000 rows) is never held as Python lists (30 MB)."""

    def __init__(self, array, digits: int = 4, block: int = 8192):
        self.array, self.digits, self.block = array, digits, block

    def __len__(self) -> int:
        return len(self.array)

    def __getitem__(self, index: int) -> list[float]:
        return rounded_rows(self.array[[index]], self.digits)[0]

    def write_json(self, stream) -> None:
        stream.write("[")
        for start in range(0, len(self.array), self.block):
            block = self.array[start:start + self.block]
            text = rows_as_json(round_like_python(block, self.digits), self.digits)
            if text is None:  # not finite, very large, or not a table of numbers: json's own way
                text = json.dumps(rounded_rows(block, self.digits), allow_nan=False)[1:-1]
            stream.write((", " if start else "") + text)
        stream.write("]")


def rows_as_json(rounded, digits: int) -> str | None:
    """``json.dumps(rounded.tolist())[1:-1]`` of a 2-D array already rounded to ``digits`` decimals
    as :func:`round_like_python` rounds, made with numpy (5× faster than ``json.dumps`` on a day's
    track); None when a value is not finite or ≥ 10^(15 − digits), or ``digits`` is not 1–4 (with
    more, repr writes values under 10^−4 as 1e-05).

    Why it is ``repr``: below 10^(15 − digits) the float spacing is under 10^−digits, so the decimal
    ``k / 10^digits`` the value was rounded to, trailing zeros dropped (one kept), is the shortest
    string that reads back as it; ``k`` is ``rint(|v|·10^digits)`` exactly (the product's error
    stays under 0.2). Plain notation throughout, as ``repr`` writes 0 and 10^−4 ≤ |v| < 10^16."""
    import numpy as np

    v = np.asarray(rounded, dtype=float)
    if not 1 <= digits <= 4 or v.ndim != 2 or v.size == 0 or not (np.abs(v) < 10.0 ** (15 - digits)).all():
        return None
    columns = v.shape[1]
    v = v.reshape(-1)
    whole, fraction = np.divmod(np.rint(np.abs(v) * 10.0 ** digits).astype(np.int64), 10 ** digits)
    int_digits = 15 - digits
    # One fixed-width slot per character ('[', '-', digits, '.', decimals, ']', ', '); the characters
    # a value does not have are masked out and the rest, in order, is the text.
    width = 2 + int_digits + 1 + digits + 3
    out = np.empty((len(v), width), dtype=np.uint8)
    keep = np.ones((len(v), width), dtype=bool)
    column = np.arange(len(v)) % columns
    out[:, 0], keep[:, 0] = ord("["), column == 0
    out[:, 1], keep[:, 1] = ord("-"), np.signbit(v)  # -0.0 is "-0.0", as repr writes it
    rest = whole
    for j in range(int_digits - 1, -1, -1):  # right-aligned, leading zeros masked (one digit kept)
        rest, digit = np.divmod(rest, 10)
        out[:, 2 + j] = digit + 48
        if j < int_digits - 1:
            keep[:, 2 + j] = whole >= 10 ** (int_digits - 1 - j)
    dot = 2 + int_digits
    out[:, dot] = ord(".")
    rest = fraction
    for j in range(digits - 1, -1, -1):  # trailing zeros masked (the first decimal kept)
        rest, digit = np.divmod(rest, 10)
        out[:, dot + 1 + j] = digit + 48
        if j > 0:
            keep[:, dot + 1 + j] = fraction % 10 ** (digits - j) != 0
    out[:, dot + digits + 1], keep[:, dot + digits + 1] = ord("]"), column == columns - 1
    out[:, dot + digits + 2], out[:, dot + digits + 3] = ord(","), ord(" ")
    keep[-1, dot + digits + 2:] = False
    return out[keep].tobytes().decode("ascii")


def _command_in(argv: list[str]) -> str:
    """The subcommand named in ``argv`` (the first word not an option), or '' for none."""
    return next((word for word in argv if not word.startswith("-")), "")


def _numpy_environment() -> None:
    """numpy's settings for this process, set before numpy loads. One BLAS thread: the command
    line's arrays are tall and thin (a day × 2 or 3 columns), where OpenBLAS's threads cost more
    than they save and give the same floats (measured on a 24 h walk: D-6.19)."""
    if "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        # And no transparent huge pages for numpy's large arrays: on a kernel that compacts memory
        # to find them (defrag "madvise"), a 24 h pdr track spent more system time and more peak
        # memory with them (measured: D-6.19).
        os.environ.setdefault("NUMPY_MADVISE_HUGEPAGE", "0")


def _one_malloc_arena() -> None:
    """All threads allocate from glibc's main arena (``mallopt(M_ARENA_MAX, 1)``, before any thread
    starts): each thread's own arena keeps what it frees, 10–20 MB of a 24 h ``pdr track``'s peak
    (the CSV parser's two threads, the heading computed ahead; DEVIATIONS D-6.19). Elsewhere a no-op."""
    import ctypes

    try:
        ctypes.CDLL(None).mallopt(-8, 1)  # M_ARENA_MAX
    except (OSError, AttributeError):
        pass


def main(argv=None) -> int:
    _numpy_environment()
    _one_malloc_arena()
    from pdr_lib.cli.commands.calibrate import normalise_argv

    argv = normalise_argv(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser(_command_in(argv))
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help()
        return 0
    from pdr_lib.io.files import UnreadableFile, WriteError
    from pdr_lib.io.format import RecordingError
    from pdr_lib.io.profile import ProfileError
    from pdr_lib.io.validate import ValidationError

    try:
        with warnings.catch_warnings():
            # numpy's overflow and invalid-value warnings mean an input too large for the arithmetic
            # (1e308 in a start, a fix, a profile): one error line, not warnings around an answer
            warnings.simplefilter("error", RuntimeWarning)
            return int(args.run(args) or 0)
    except RuntimeWarning as warning:
        print(f"pdr: error: a number in the input is too large for the computation ({one_line(warning)}): "
              "look for values such as 1e308 in the recording, its sidecar, the profile or the fixes",
              file=sys.stderr)
        return 2
    except (RecordingError, InputError, ProfileError, UnreadableFile, WriteError) as error:
        print(f"pdr: error: {one_line(error)}", file=sys.stderr)
        return 2
    except ValidationError as error:
        where = f"{error.field}: " if error.field else ""
        print(f"pdr: error: {where}{one_line(error)}", file=sys.stderr)
        return 2
    except FileNotFoundError as error:
        print(f"pdr: error: {error.filename}: no such file", file=sys.stderr)
        return 2
    except PermissionError as error:
        print(f"pdr: error: {error.filename}: permission denied", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
    except OSError as error:  # a directory, a symlink loop …: say which file (writes: WriteError)
        name = f"{error.filename}: " if error.filename not in (None, "") else ""
        print(f"pdr: error: {name}{one_line(error.strerror or error)}", file=sys.stderr)
        return 2


def console_main() -> None:
    """The ``pdr`` console script and ``python -m pdr_lib``: run :func:`main`, flush, leave.

    Everything is written and closed by then; leaving by ``os._exit`` skips the interpreter's
    teardown, which frees a big recording object by object (0.07–0.12 s after a 24 h ``pdr track``,
    measured). A closed pipe on the last flush is not an error (nothing else was left to say)."""
    status = main()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except BrokenPipeError:
        pass
    os._exit(status)


def rounded_rows(array, digits: int = 4, block: int = 8192) -> list[list[float]]:
    """Rows of a 2-D array as lists of Python floats rounded as ``round`` rounds (JSON output),
    converted a block at a time so a day's track is never held twice."""
    rows = []
    for start in range(0, len(array), block):
        rows += round_like_python(array[start:start + block], digits).tolist()
    return rows


def round_like_python(values, digits: int):
    """``round(x, digits)`` of every element, bit for bit, with numpy.

    ``rint(x·10^d) / 10^d`` is Python's answer (the division of two exactly held integers is
    correctly rounded) unless the product's own rounding moved it across a half, or it is too large
    for exact integers; those few elements (2 in 2 M random positions) are rounded by ``round``."""
    import numpy as np

    values = np.asarray(values, dtype=float)
    scale = 10.0 ** digits
    with np.errstate(over="ignore", invalid="ignore"):  # 1e308 overflows here; ``round`` redoes it below
        scaled = values * scale
        out = np.rint(scaled) / scale
        off_half = np.abs(scaled - np.floor(scaled) - 0.5)
    doubtful = np.flatnonzero(~(off_half > 1e-6) | ~(np.abs(scaled) < 2.0 ** 52))
    flat_in, flat_out = values.reshape(-1), out.reshape(-1)
    for i in doubtful.tolist():
        flat_out[i] = round(float(flat_in[i]), digits)
    return out


def one_line(error) -> str:
    """An error's message on one line with control bytes escaped (never NULs on a terminal)."""
    from pdr_lib.io.validate import printable

    return printable(" ".join(str(error).split()), 400)
