"""The simulated board's URL options (docs/design.md §9), checked before anything opens."""

from __future__ import annotations

from dataclasses import dataclass

from prctl.boards.registry import BoardUrl
from prctl.boards.sim.faults import FAULTS
from prctl.boards.url_options import option_error, quantity, require_values
from prctl.config import RigConfig, with_plant
from prctl.errors import BoardUrlError, ConfigError
from prctl.plan.planner import Pose, travel_problem
from prctl.text import shown

FORM = (
    "sim://[?seed=INT][&noise=VOLTS][&plant=NAME|PATH.toml][&theta=ANGLE][&xoa=LENGTH]"
    f"[&fault={'|'.join(FAULTS)}[&at=SECONDS]][&pacing=host|board]; bare numbers: "
    "noise V, theta rad, xoa in (the joint, default home), at s after the board opens (default 0)"
)
OPTIONS = frozenset({"seed", "noise", "plant", "theta", "xoa", "fault", "at", "pacing"})
#: `pacing=`: whether the simulated board has a pacer (default host: none, as today's
#: single-point boards, so that `--pacing auto` plays on the host's loop)
PACINGS = ("host", "board")
#: the potentiometers span +-5 V: noise beyond a volt is no reading at all (and 1e308
#: would overflow the A/D's conversion)
MAX_NOISE_V = 1.0
MAX_SEED = 2**64 - 1


@dataclass(frozen=True)
class Fault:
    kind: str  # a key of `FAULTS`
    at: float  # s after the board opened


@dataclass(frozen=True)
class SimOptions:
    seed: int
    noise: float  # V, standard deviation on each potentiometer reading
    plant: RigConfig  # the rig as the plant is (the rig itself unless overlaid)
    start: Pose
    fault: Fault | None
    #: it can play a table on its own clock (`pacing=board`)
    pacer: bool = False


def parse_sim_options(url: BoardUrl, rig: RigConfig) -> SimOptions:
    """The options of a `sim://` URL; anything wrong is one `BoardUrlError` line."""
    if url.path:
        raise _error(url, f"sim:// takes no path, got {shown(url.path)}")
    require_values(url, FORM)
    opts = url.options
    seed = _seed(url, opts.get("seed", "0"))
    noise = _quantity(url, "noise", opts.get("noise", "0"), "V", "V")
    if not 0 <= noise <= MAX_NOISE_V:
        raise _error(url, f"noise must be from 0 to {MAX_NOISE_V:g} V, got {shown(opts['noise'])}")
    plant = rig
    if "plant" in opts:
        try:
            plant = with_plant(rig, opts["plant"])
        except ConfigError as exc:
            raise _error(url, f"plant: {exc}") from None
    start = Pose(
        theta=_quantity(url, "theta", opts["theta"], "rad", "rad") if "theta" in opts else 0.0,
        xoa=(
            _quantity(url, "xoa", opts["xoa"], "in", "m")
            if "xoa" in opts
            else rig.geometry.xoa_home
        ),
    )
    problem = travel_problem(start, rig.theta.travel, rig.xoa.travel)
    if problem is not None:
        raise _error(url, problem)
    pacing = opts.get("pacing", "host")
    if pacing not in PACINGS:
        raise _error(url, f"pacing must be host or board, got {shown(pacing)}")
    return SimOptions(
        seed=seed,
        noise=noise,
        plant=plant,
        start=start,
        fault=_fault(url, opts),
        pacer=pacing == "board",
    )


def check_url(url: BoardUrl, rig: RigConfig) -> None:
    """Refuse a bad `sim://` URL without opening the board (the registry's `check_url`)."""
    parse_sim_options(url, rig)


def without_faults(url: BoardUrl) -> bool:
    """Whether `url` names a simulated board with no fault: what the serial emulator
    puts behind its converters (a faulty line is its tests' to make)."""
    return url.scheme == "sim" and "fault" not in url.options


def _fault(url: BoardUrl, opts: dict[str, str]) -> Fault | None:
    if "fault" not in opts:
        if "at" in opts:
            raise _error(url, "option 'at' needs a fault")
        return None
    kind = opts["fault"]
    if kind not in FAULTS:
        raise _error(url, f"unknown fault {shown(kind)}")
    at = _quantity(url, "at", opts.get("at", "0"), "s", "s")
    if at < 0:
        raise _error(url, f"at must be at least 0 s, got {shown(opts['at'])}")
    return Fault(kind=kind, at=at)


def _seed(url: BoardUrl, text: str) -> int:
    # digits and length first: int() of thousands of digits is refused by Python itself
    if not (text.isdigit() and len(text) <= len(str(MAX_SEED)) and int(text) <= MAX_SEED):
        raise _error(url, f"seed must be a whole number from 0 to {MAX_SEED}, got {shown(text)}")
    return int(text)


def _quantity(url: BoardUrl, key: str, text: str, bare_unit: str, si_unit: str) -> float:
    return quantity(url, key, text, bare_unit=bare_unit, si_unit=si_unit, form=FORM)


def _error(url: BoardUrl, message: str) -> BoardUrlError:
    return option_error(url, message, FORM)
