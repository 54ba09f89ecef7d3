"""The ``pdr`` command line (also ``python -m pdr_lib``).

Bad input exits with status 2 and one line on stderr saying what is wrong and where — never a
traceback. Repairs made while reading (see :mod:`pdr_lib.recording`) are reported on stderr.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import json
import os
import pkgutil
import re
import sys
import warnings
from pathlib import Path

from . import __version__, commands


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


def check_output_path(path, option: str) -> None:
    """An output file's directory must exist (one clear line instead of a failed write later)."""
    if path is None:
        return
    if not str(path).strip():
        raise InputError(f"{option}: expected a file name, got ''")
    from pathlib import Path

    parent = Path(path).parent
    if not parent.is_dir():
        raise InputError(f"{option} {path}: directory {parent} does not exist")
    if Path(path).is_dir():  # (a recorder wrote OUT.json beside it before failing on OUT)
        raise InputError(f"{option} {path}: is a directory, not a file name")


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
    than they save (0.37 s → 0.06 s for one calibration pass over a 24 h walk on two cores) and
    give the same floats."""
    if "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        # And no transparent huge pages for numpy's large arrays: on a kernel that compacts memory
        # to find them (defrag "madvise"), a 24 h pdr track spent 0.3–0.4 s more system time and
        # 20 MB more peak memory with them (measured: sys 0.76–0.93 s → 0.41–0.47 s, 288 → 268 MB).
        os.environ.setdefault("NUMPY_MADVISE_HUGEPAGE", "0")


def _one_malloc_arena() -> None:
    """All threads allocate from glibc's main arena (``mallopt(M_ARENA_MAX, 1)``, before any thread
    starts): each thread's own arena keeps what it frees, 10–20 MB of a 24 h ``pdr track``'s peak
    (the CSV parser's two threads, the heading computed ahead). Elsewhere a no-op."""
    import ctypes

    try:
        ctypes.CDLL(None).mallopt(-8, 1)  # M_ARENA_MAX
    except (OSError, AttributeError):
        pass


def main(argv=None) -> int:
    _numpy_environment()
    _one_malloc_arena()
    from .commands.calibrate import normalise_argv

    argv = normalise_argv(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser(_command_in(argv))
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help()
        return 0
    from .files import UnreadableFile
    from .profile import ProfileError
    from .recording import RecordingError
    from .validate import ValidationError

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
    except (RecordingError, InputError, ProfileError, UnreadableFile) as error:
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
    except OSError as error:  # a directory, a full disk, a symlink loop …: say which file
        name = error.filename if error.filename is not None else ""
        print(f"pdr: error: {name}: {error.strerror or error}", file=sys.stderr)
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
    from .validate import printable

    return printable(" ".join(str(error).split()), 400)
