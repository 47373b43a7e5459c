"""Checks of user input that must fail fast, with one line naming the file and the field.

Everything here runs BEFORE any computing, so that a bad flag or an unwritable
output path is refused in milliseconds, not after minutes of expansion.  Each
check raises :class:`pinlocal.errors.ModelError` (the command line prints its
one line and exits with status 2).

Documented limits (also in the README and ``--help``):

* :data:`MAX_ORDER` = 32: the highest ``--order`` of ``expand``, ``analyze``,
  ``minors``, ``plot`` and ``show``.  The automatic schedule of ``analyze``
  stops at 16; the number of monomials grows like ``C(n + K, K)``, so orders
  above 32 are out of reach for every linkage worth a local analysis.
* :data:`MAX_MAGNITUDE` = 1e300: the largest absolute value of a model number
  (coordinate, screw entry, parameter) and of a joint value (``--at``), so that
  every number converts to a double with headroom for the sums of the
  numerical steps (the analysis itself is made dimensionless first: a model
  drawn at 1e150 gets the answer of the same model drawn at 1).  Floating
  ``minors --k K`` needs ``size^K`` below it too (a K-minor scales like the
  K-th power of the model's size): rescale the model.
* ``--tol``: ``0 < tol < 1`` and finite.
"""
from __future__ import annotations

import math
import os
from typing import Any, Sequence

from .errors import ModelError

__all__ = ["MAX_ORDER", "MAX_MAGNITUDE", "finite_number", "joint_values", "tolerance", "order",
           "check_output_path", "validate_arguments", "minor_size", "minor_scale", "one_line", "free_joints",
           "check_numbers", "xml_numbers", "nonzero_axis",
           "joint_value_limit", "check_joint_values"]

MAX_ORDER = 32
MAX_MAGNITUDE = 1e300


def one_line(text: str) -> str:
    """``text`` with control characters escaped (``\\n``, ``\\t``, ``\\x1b``...), so it prints as one line.

    Used for every name from a model file that reaches text output or an error
    message: a joint called ``"a\\nb"`` must not break a report into two lines.

    Examples
    --------
    >>> one_line("knee\\nleft\\t\\x1b[31m")
    'knee\\\\nleft\\\\t\\\\x1b[31m'
    >>> one_line("Gelenk ü")
    'Gelenk ü'
    """
    if text.isprintable():
        return text
    out = []
    for ch in text:
        if ch.isprintable() or ch == " ":
            out.append(ch)
        else:
            out.append(ch.encode("unicode_escape").decode("ascii"))
    return "".join(out)


_RESCALE = "rescale: answers do not depend on the unit of length"


def finite_number(value: float, where: str, limit: float = MAX_MAGNITUDE, hint: str = _RESCALE) -> float:
    """``value`` as a float, refused unless finite with ``|value| <= limit``.

    Examples
    --------
    >>> finite_number(2.5, "m.toml: joint 'a'.point[0]")
    2.5
    >>> finite_number(float("nan"), "--at")
    Traceback (most recent call last):
    ...
    pinlocal.errors.ModelError: --at: nan is not a finite number
    """
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ModelError(f"{where}: {value!r} is not a number") from None
    if not math.isfinite(v):
        raise ModelError(f"{where}: {v} is not a finite number")
    if abs(v) > limit:
        raise ModelError(f"{where}: {v:g} is larger in magnitude than {limit:g} ({hint})")
    return v


def joint_values(text: str, where: str = "--at") -> list[float]:
    """Parse ``"0.1,-0.2,0"`` into finite floats (``--at``).

    Examples
    --------
    >>> joint_values("0.5, -1e-3,0")
    [0.5, -0.001, 0.0]
    """
    out = []
    for i, tok in enumerate(t for t in text.replace(" ", "").split(",") if t != ""):
        try:
            v = float(tok)
        except ValueError:
            raise ModelError(f"{where} {one_line(text)}: value {i + 1} '{one_line(tok)}' is not a number "
                             "(expected comma-separated numbers)") from None
        out.append(finite_number(v, f"{where}: value {i + 1}"))
    return out


def tolerance(value: float, where: str = "--tol") -> float:
    """A relative tolerance: finite with ``0 < tol < 1``.

    Examples
    --------
    >>> tolerance(1e-9)
    1e-09
    >>> tolerance(0)
    Traceback (most recent call last):
    ...
    pinlocal.errors.ModelError: --tol 0: must be a number with 0 < tol < 1
    """
    v = float(value)
    if not (math.isfinite(v) and 0.0 < v < 1.0):
        raise ModelError(f"{where} {value:g}: must be a number with 0 < tol < 1")
    return v


def order(value: int, where: str = "--order", maximum: int = MAX_ORDER) -> int:
    """An approximation / expansion order ``1 <= value <= maximum``.

    Examples
    --------
    >>> order(4)
    4
    >>> order(1000)
    Traceback (most recent call last):
    ...
    pinlocal.errors.ModelError: --order 1000: must be between 1 and 32 (the documented maximum order)
    """
    if not isinstance(value, int) or isinstance(value, bool) or not 1 <= value <= maximum:
        raise ModelError(f"{where} {value}: must be between 1 and {maximum} (the documented maximum order)")
    return value


def minor_size(k: int, rows: int, cols: int, where: str = "--k") -> int:
    """Minor size of a ``rows x cols`` Jacobian: ``1 <= k <= min(rows, cols)`` (there are no larger minors).

    ``rows`` is ``6 gamma`` and ``cols`` the number of joints ``n``: the seed's count
    ``C(6 gamma, k) C(n, k)`` is 0 beyond that bound.

    Examples
    --------
    >>> minor_size(3, 6, 4)
    3
    >>> minor_size(999, 6, 4)
    Traceback (most recent call last):
    ...
    pinlocal.errors.ModelError: --k 999: a 6 x 4 Jacobian has no 999-minors (1 <= k <= 4)
    """
    bound = min(rows, cols)
    if not 1 <= k <= bound:
        raise ModelError(f"{where} {k}: a {rows} x {cols} Jacobian has no {k}-minors (1 <= k <= {bound})")
    return k


def minor_scale(k: int, size: float, exact: bool, where: str = "--k") -> None:
    """Refuse floating ``k``-minors that overflow: a k-minor of a model of size ``size`` scales like ``size^k``.

    Examples
    --------
    >>> minor_scale(3, 1e150, exact=True)       # exact arithmetic does not overflow
    >>> minor_scale(3, 1e150, exact=False)
    Traceback (most recent call last):
    ...
    pinlocal.errors.ModelError: --k 3: the 3-minors of a floating model with numbers up to 1e+150 exceed 1e+300 (they scale like size^3); rescale the model or write it in integers
    """
    if exact or size <= 1.0:
        return
    if k * math.log10(size) > math.log10(MAX_MAGNITUDE):
        raise ModelError(f"{where} {k}: the {k}-minors of a floating model with numbers up to {size:g} exceed "
                         f"{MAX_MAGNITUDE:g} (they scale like size^{k}); rescale the model or write it in integers")


def check_output_path(path: str, field: str) -> str:
    """Refuse an output file that cannot be written, before anything is computed.

    The folder must exist and accept a new file (checked by creating and removing
    a probe file, since ``os.access`` says yes to root everywhere, ``/proc``
    included); an existing file must be a writable regular file (it is not
    modified here).

    Parameters
    ----------
    path : str
        The output file named by the user.
    field : str
        The flag that named it (``"--out"``, ``"--html"``), for the message.

    Returns
    -------
    str
        ``path`` unchanged.

    Examples
    --------
    >>> check_output_path("/nonexistent-folder/x.png", "--out")
    Traceback (most recent call last):
    ...
    pinlocal.errors.ModelError: --out /nonexistent-folder/x.png: folder '/nonexistent-folder' does not exist
    """
    shown = one_line(str(path))
    if not path:
        raise ModelError(f"{field}: empty file name")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.exists(folder):
        raise ModelError(f"{field} {shown}: folder '{one_line(os.path.dirname(path) or '.')}' does not exist")
    if not os.path.isdir(folder):
        raise ModelError(f"{field} {shown}: '{one_line(os.path.dirname(path))}' is not a folder")
    if os.path.isdir(path):
        raise ModelError(f"{field} {shown}: is a folder, expected a file name")
    if os.path.exists(path):
        if not os.path.isfile(path):
            raise ModelError(f"{field} {shown}: not a regular file")
        try:
            with open(path, "ab"):
                pass
        except OSError as exc:
            raise ModelError(f"{field} {shown}: cannot write ({exc.strerror})") from None
        return path
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except OSError as exc:
        raise ModelError(f"{field} {shown}: cannot write ({exc.strerror})") from None
    os.close(fd)
    try:
        os.unlink(path)
    except OSError:   # pragma: no cover - created but not removable: leave it, the command overwrites it
        pass
    return path


# flags checked by name, for every command that has them (new commands get the checks for free)
_ORDER_FLAGS = ("order",)
_COUNT_FLAGS = {"k": 1, "steps": 1, "samples": 0, "workers": 1}
_POSITIVE_FLAGS = ("step", "window", "time_limit")
_OUTPUT_FLAGS = {"out": "--out", "html": "--html", "plot": "--plot", "png": "--png"}


def validate_arguments(args: Any) -> None:
    """Check the parsed command line before the model is loaded (one line per failure).

    Looks at the attributes ``tol``, ``order``, ``k``, ``steps``, ``samples``,
    ``workers``, ``step``, ``window``, ``time_limit``, ``max_seconds``, ``at`` and the output
    files ``out``, ``html``, ``plot``; attributes a command does not have, or
    that are ``None``, are skipped.
    """
    model = getattr(args, "model", None)
    pre = f"{one_line(str(model))}: " if model else ""

    def get(name: str) -> Any:
        return getattr(args, name, None)

    if get("tol") is not None:
        tolerance(get("tol"), f"{pre}--tol")
    for name in _ORDER_FLAGS:
        if get(name) is not None:
            order(get(name), f"{pre}--{name}")
    for name, low in _COUNT_FLAGS.items():
        v = get(name)
        if v is not None and v < low:
            raise ModelError(f"{pre}--{name.replace('_', '-')} {v}: must be an integer >= {low}")
    for name in _POSITIVE_FLAGS:
        v = get(name)
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ModelError(f"{pre}--{name.replace('_', '-')} {v:g}: must be a finite number > 0")
    v = get("max_seconds")
    if v is not None and not (math.isfinite(v) and v > 0):
        raise ModelError(f"{pre}--max-seconds {v:g}: must be a finite number of seconds > 0")
    if isinstance(get("at"), str):
        joint_values(get("at"), f"{pre}--at")
    for name, flag in _OUTPUT_FLAGS.items():
        v = get(name)
        if isinstance(v, str):
            check_output_path(v, flag)


def free_joints(mechanism: Any) -> list[str]:
    """Names of the joints that lie in no loop (serial joints: they move freely, J has a zero column).

    The rule is the same for every model format: such joints are kept as variables
    (each adds one to the differential and the local DOF) and named in a note of
    ``analyze``; a model with no loop at all is refused by every reader.
    """
    used = {j for lp in mechanism.loops for j in lp.joints}
    return [nm for i, nm in enumerate(mechanism.joint_names) if i not in used]


JOINT_VALUE_FACTOR = 1e6


def joint_value_limit(mechanism: Any) -> float:
    """Largest ``|value|`` of a joint value (``--at``, ``--sweep`` ends, path files): ``1e6 * max(1, size)``.

    ``size`` is the largest screw entry (a length in the model's unit), so the bound follows the
    unit of length; for angles it is a million radians.  Beyond it the continuation's steps and
    power series overflow double precision (and the work is unbounded).
    """
    size = max((abs(float(v)) for v in mechanism.screw_array().ravel()), default=0.0)
    return JOINT_VALUE_FACTOR * max(1.0, size)


def check_joint_values(mechanism: Any, values: Any, where: str) -> None:
    """Every joint value finite with ``|v| <= joint_value_limit(mechanism)``; ``values``: a sequence or ``{name: v}``."""
    limit = joint_value_limit(mechanism)
    items = values.items() if isinstance(values, dict) else enumerate(values)
    for key, v in items:
        label = f"'{one_line(str(key))}'" if isinstance(key, str) else f"value {key + 1}"
        finite_number(v, f"{where}: {label}", limit,
                      "joint values are at most a million radians, or a million model sizes for sliders")


def xml_numbers(text: str, count: int | None, where: str) -> list[float]:
    """The whitespace-separated numbers of an XML attribute, each finite and at most :data:`MAX_MAGNITUDE`.

    Examples
    --------
    >>> xml_numbers("0 0 1", 3, "a.urdf: joint 'j' <axis xyz>")
    [0.0, 0.0, 1.0]
    >>> xml_numbers("nan 0 1", 3, "a.urdf: joint 'j' <axis xyz>")
    Traceback (most recent call last):
    ...
    pinlocal.errors.ModelError: a.urdf: joint 'j' <axis xyz>: nan is not a finite number
    """
    parts = text.split()
    if count is not None and len(parts) != count:
        raise ModelError(f"{where}: expected {count} numbers, got '{one_line(text)}'")
    out = []
    for tok in parts:
        try:
            v = float(tok)
        except ValueError:
            raise ModelError(f"{where}: '{one_line(tok)}' is not a number") from None
        out.append(finite_number(v, where))
    return out


def nonzero_axis(axis: Sequence[float], where: str) -> None:
    """Refuse a joint axis of (numerically) zero length: it is no direction (URDF and MJCF normalise the rest)."""
    if math.sqrt(sum(float(a) * float(a) for a in axis)) < 1e-9:
        raise ModelError(f"{where}: zero axis ({' '.join(f'{a:g}' for a in axis)}): a joint axis needs a direction")


def check_numbers(values: Sequence[float], where: str) -> None:
    """Every entry finite with ``|v| <= MAX_MAGNITUDE`` (model numbers read by a parser we do not own)."""
    for i, v in enumerate(values):
        finite_number(v, f"{where}[{i}]")
