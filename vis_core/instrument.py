"""The whole instrument, floor to tunnel junction: chain, head and z feedback, and its noise budget.

    floor Y0 ──chain T(f)──▶ top of the chain ──head H(f)──▶ tip–sample motion d
                                                              │
                        loop off: the gap moves d             │ loop on: gap = S·d, image = T_loop·d

* T(f) = X_top/Y0, the isolation chain (:class:`vis_core.Chain`, Oliva et al. 1992 Eqs. 4–6
  generalised to any element);
* H(f) = r²/(1 − r² + jr/Q), r = f/f0: how the head's own mechanical loop turns motion of the
  top of the chain into tip–sample motion (Pohl, IBM J. Res. Dev. 30, 417 (1986);
  :func:`vis_core.head_transfer`);
* S and T_loop, the z feedback loop's sensitivity and complementary sensitivity (Park and
  Quate 1987; :mod:`vis_core.feedback`).

For a floor displacement PSD S_floor [m²/Hz] the spectra are
S_d = |H|²|T|² S_floor (the tip–sample motion: the gap noise with the feedback off, what
:func:`vis_core.noise_budget` computes), |S|² S_d (the gap, hence current, noise with the
feedback on) and |T_loop|² S_d (false topography). Every rms is √∫ over a stated band —
the gap's ``band_hz`` (default the whole grid), the floor's ``rms_band_hz`` (default the floor's
valid band) — integrated exactly as a power law per grid segment (:func:`vis_core.budget.band_power`)
on a grid refined across every mode of the chain, the head resonance and the piezo resonance.

Where the lumped model is not to be trusted: above the lowest first flexural mode of a plate
or standing wave in an element (:meth:`vis_core.Chain.validity`) the chain is no longer
masses on springs. The budget reports that frequency and the share of each rms² that comes
from above it, so that a result dominated by that range can be recognised (and the page can
shade it).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from . import validation as _v
from .budget import DEFAULT_TARGET_M, POINTS_PER_DECADE, band_power, cumulative_rms, modal_refinement
from .chain import Chain, ChainStatics, chain_statics
from .errors import StackValueError
from .feedback import FeedbackLoop, LoopMargins
from .floor import FloorSpectrum, criterion_spectrum, default_frequency_grid
from .head import DEFAULT_HEAD_Q, PAPER_HEAD_F0_HZ, head_transfer
from .wording import in_units, number

#: Default frequency range [Hz] of a budget on a named floor criterion (as vis_core.floor's grid).
DEFAULT_RANGE_HZ = (0.5, 20_000.0)
#: Points per decade of a named floor criterion's spectrum (the budget refines its own grid).
FLOOR_POINTS_PER_DECADE = 40


@dataclass(frozen=True, eq=False)
class Instrument:
    """An STM from the floor up: its isolation chain, its head and (optionally) its z feedback.

    Parameters
    ----------
    chain : Chain
        The isolation chain; its top mass carries the head.
    head_f0_hz : float
        The head's mechanical-loop resonance f0 [Hz] (Pohl 1986), > 0.
    head_q : float
        Its quality factor Q [-], > 0.
    loop : FeedbackLoop, optional
        The z feedback loop; None budgets the feedback-off case only.
    label : str
    """

    chain: Chain
    head_f0_hz: float = PAPER_HEAD_F0_HZ
    head_q: float = DEFAULT_HEAD_Q
    loop: FeedbackLoop | None = None
    label: str = "instrument"

    def __post_init__(self):
        if not isinstance(self.chain, Chain):
            raise StackValueError("chain", self.chain, "a vis_core.Chain")
        object.__setattr__(self, "head_f0_hz", _v.positive_scalar("head_f0_hz", self.head_f0_hz))
        object.__setattr__(self, "head_q", _v.positive_scalar("head_q", self.head_q))
        if self.loop is not None and not isinstance(self.loop, FeedbackLoop):
            raise StackValueError("loop", self.loop, "None or a vis_core.FeedbackLoop")
        object.__setattr__(self, "label", str(self.label)[:200])

    def budget(
        self,
        floor="VC-C",
        target_m: float = DEFAULT_TARGET_M,
        band_hz=None,
        freq_range_hz=None,
        freq_hz=None,
        rms_band_hz=None,
    ) -> InstrumentBudget:
        """:func:`instrument_budget` of this instrument."""
        return instrument_budget(
            self.chain,
            floor,
            self.head_f0_hz,
            self.head_q,
            self.loop,
            target_m,
            band_hz,
            freq_range_hz,
            freq_hz,
            rms_band_hz,
            _stacklevel=3,
        )

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "chain": self.chain.to_dict(),
            "head_f0_hz": self.head_f0_hz,
            "head_q": self.head_q,
            "loop": None if self.loop is None else self.loop.to_dict(),
        }

    @classmethod
    def from_dict(cls, data) -> Instrument:
        if not isinstance(data, dict) or "chain" not in data:
            raise StackValueError("instrument", data, "a mapping with 'chain' (and head_f0_hz, head_q, loop)")
        loop = data.get("loop")
        return cls(
            Chain.from_dict(data["chain"]),
            data.get("head_f0_hz", PAPER_HEAD_F0_HZ),
            data.get("head_q", DEFAULT_HEAD_Q),
            None if loop is None else FeedbackLoop.from_dict(loop),
            str(data.get("label", "instrument")),
        )


@dataclass(frozen=True, eq=False)
class InstrumentBudget:
    """Displacement spectra from the floor to the tunnel gap, with the feedback off and on.

    Arrays have shape (m,) on ``freq_hz``. The gap and topography rms [m] are over
    ``band_hz`` (default the whole grid: the head passes frame motion as (f/f0)², so the gap rms
    hardly depends on the grid's low edge); the floor and chain-top rms are over
    ``rms_band_hz`` (default the floor's valid band, 1–80 Hz for a VC criterion, where a
    floor rms means something), as in :class:`vis_core.NoiseBudget`.

    Attributes
    ----------
    freq_hz : ndarray
        [Hz].
    band_hz : tuple of float
        (low, high) [Hz]: the band of the gap and topography rms and of the current noise.
    rms_band_hz : tuple of float
        (low, high) [Hz]: the band of ``floor_rms_m`` and ``top_rms_m``.
    floor_psd, top_psd, tip_sample_psd : ndarray
        Displacement PSDs [m²/Hz]: floor, top of the chain, tip–sample motion d (= the gap
        with the feedback off).
    gap_psd_loop_on, topography_psd : ndarray or None
        |S|² S_d and |T_loop|² S_d [m²/Hz] (None without a loop).
    chain_transmissibility, head_transfer : ndarray, complex
        T = X_top/Y0 and H [-].
    sensitivity, complementary_sensitivity : ndarray, complex, or None
        S and T_loop of the feedback [-].
    floor_rms_m, top_rms_m : float
        rms over ``rms_band_hz`` [m].
    gap_rms_loop_off_m : float
        rms of the tip–sample motion over ``band_hz`` [m] (the gap with the feedback off).
    gap_rms_loop_on_m, topography_rms_m : float
        rms over the band [m] (NaN without a loop).
    current_noise_loop_off, current_noise_loop_on : float
        rms of δI/I = κ_t·gap [-] (κ_t = the loop's tunnelling sensitivity, or 1 decade/Å).
    cumulative_gap_loop_off_m, cumulative_gap_loop_on_m, cumulative_topography_m : ndarray
        rms [m] from the band's low edge up to each frequency (0 below the band; the last
        two NaN without a loop).
    target_m : float
        Gap target [m].
    margin_db_loop_off, margin_db_loop_on : float
        20·log10(target/gap rms) [dB]; ≥ 0 passes (NaN without a loop).
    passes_loop_off, passes_loop_on : bool or None
    validity_limit_hz : float
        Lowest frequency where the lumped chain fails (inf if none is stated) [Hz].
    validity_limit_what : str
        What sets it.
    untrusted_share_loop_off, untrusted_share_loop_on : float
        Share of the gap rms² (feedback off / on) within the band that comes from above
        ``validity_limit_hz`` [-].
    loop_margins : LoopMargins or None
    statics : ChainStatics
    floor_label : str
    head_f0_hz, head_q : float
    integration : str
    """

    freq_hz: np.ndarray
    band_hz: tuple
    rms_band_hz: tuple
    floor_psd: np.ndarray
    top_psd: np.ndarray
    tip_sample_psd: np.ndarray
    gap_psd_loop_on: np.ndarray | None
    topography_psd: np.ndarray | None
    chain_transmissibility: np.ndarray
    head_transfer: np.ndarray
    sensitivity: np.ndarray | None
    complementary_sensitivity: np.ndarray | None
    floor_rms_m: float
    top_rms_m: float
    gap_rms_loop_off_m: float
    gap_rms_loop_on_m: float
    topography_rms_m: float
    current_noise_loop_off: float
    current_noise_loop_on: float
    cumulative_gap_loop_off_m: np.ndarray
    cumulative_gap_loop_on_m: np.ndarray
    cumulative_topography_m: np.ndarray
    target_m: float
    margin_db_loop_off: float
    margin_db_loop_on: float
    passes_loop_off: bool
    passes_loop_on: bool | None
    validity_limit_hz: float
    validity_limit_what: str
    untrusted_share_loop_off: float
    untrusted_share_loop_on: float
    loop_margins: LoopMargins | None
    statics: ChainStatics
    floor_label: str
    head_f0_hz: float
    head_q: float
    integration: str = "exact power law per log-grid segment, over band_hz"

    @property
    def band_text(self) -> str:
        """The gap band as text, e.g. "0.5 Hz–20 kHz"."""
        return _band_text(self.band_hz)

    def verdict(self) -> str:
        """Plain-text verdict in pm, with the feedback off and on, each with its band."""
        pm = 1e12
        lines = [
            f"floor {self.floor_label}: {_fmt_m(self.floor_rms_m)} rms, top of the chain "
            f"{_fmt_m(self.top_rms_m)} rms ({_band_text(self.rms_band_hz)})",
            f"feedback off: gap (tip–sample) noise {number(self.gap_rms_loop_off_m * pm)} pm rms ({self.band_text}) — "
            f"{'passes' if self.passes_loop_off else 'fails'} the {number(self.target_m * pm, 6)} pm target by "
            f"{abs(self.margin_db_loop_off):.1f} dB",
        ]
        if self.loop_margins is not None:
            lines.append(
                f"feedback on: gap (current) noise {number(self.gap_rms_loop_on_m * pm)} pm rms, false topography "
                f"{number(self.topography_rms_m * pm)} pm rms ({self.band_text}) — "
                f"{'passes' if self.passes_loop_on else 'fails'} by {abs(self.margin_db_loop_on):.1f} dB; loop crossover "
                f"{number(self.loop_margins.crossover_hz, 4)} Hz, phase margin {number(self.loop_margins.phase_margin_deg)}°, "
                f"gain margin {number(self.loop_margins.gain_margin_db)} dB"
            )
        if math.isfinite(self.validity_limit_hz):
            lines.append(
                f"lumped model trusted below {_fmt_hz(self.validity_limit_hz)} ({self.validity_limit_what}): "
                f"{self.untrusted_share_loop_off:.1%} of the feedback-off gap rms² comes from above it"
            )
        if not self.statics.ok:
            lines.append("static check: " + "; ".join(self.statics.warnings))
        return "\n".join(lines)


def _fmt_m(x: float) -> str:
    """A displacement [m] in pm, nm, µm or mm, three significant digits (999.96 pm reads '1 nm')."""
    if not math.isfinite(x):
        return "n/a"
    return in_units(x, (("mm", 1e-3), ("µm", 1e-6), ("nm", 1e-9), ("pm", 1e-12)))


def _band_text(band) -> str:
    return f"{_fmt_hz(band[0])}–{_fmt_hz(band[1])}"


def _fmt_hz(f: float) -> str:
    """A frequency to 4 significant digits: '0.5 Hz', '20 kHz' (999.96 Hz reads '1 kHz')."""
    return in_units(f, (("MHz", 1e6), ("kHz", 1e3), ("Hz", 1.0)), 4)


def _floor_spectrum(floor, freq_range_hz) -> FloorSpectrum:
    if isinstance(floor, FloorSpectrum):
        return floor
    if isinstance(floor, str):
        lo, hi = _range(freq_range_hz)
        return criterion_spectrum(floor, default_frequency_grid(lo, hi, FLOOR_POINTS_PER_DECADE))
    raise StackValueError("floor", floor, "a FloorSpectrum or a criterion name such as 'VC-C'")


def _range(freq_range_hz) -> tuple:
    if freq_range_hz is None:
        return DEFAULT_RANGE_HZ
    try:
        lo, hi = freq_range_hz
    except (TypeError, ValueError):
        raise StackValueError("freq_range_hz", freq_range_hz, "(low, high) [Hz]") from None
    lo = _v.positive_scalar("freq_range_hz", lo)
    hi = _v.positive_scalar("freq_range_hz", hi)
    if hi <= lo:
        raise StackValueError("freq_range_hz", freq_range_hz, "(low, high) with high > low [Hz]")
    _v.at_most("freq_range_hz", np.asarray(hi), _v.MAX_FREQUENCY_HZ, freq_range_hz, "Hz")
    return lo, hi


def _grid(chain: Chain, floor: FloorSpectrum, head_f0: float, head_q: float, loop, band) -> np.ndarray:
    lo, hi = floor.freq_hz[0], floor.freq_hz[-1]
    parts = [default_frequency_grid(lo, hi, POINTS_PER_DECADE), floor.freq_hz, np.asarray(band, dtype=float)]
    modes = chain.modes()
    if modes.natural_frequencies_hz.size:
        parts.append(modal_refinement(modes.natural_frequencies_hz, modes.damping_ratios))
    parts.append(modal_refinement([head_f0], [0.5 / head_q]))
    if loop is not None:
        parts.append(modal_refinement([loop.piezo_resonance_hz], [0.5 / loop.piezo_q]))
    f = np.unique(np.concatenate(parts))
    f = f[(f >= lo) & (f <= hi)]
    _v.check_grid_size("budget grid", f.size)
    return f


def _band_stats(f: np.ndarray, psd: np.ndarray, band, f_valid: float):
    """(rms over band, cumulative rms from the band's low edge (0 below it), share of rms² above f_valid)."""
    total = float(band_power(f, psd, band))
    inside = (f >= band[0]) & (f <= band[1])
    cum = np.zeros_like(f)
    cum[inside] = cumulative_rms(f[inside], psd[inside])
    cum[f > band[1]] = cum[inside][-1]
    if not math.isfinite(f_valid) or f_valid >= band[1] or total == 0:
        share = 0.0
    elif f_valid <= band[0]:
        share = 1.0
    else:
        share = float(band_power(f, psd, (f_valid, band[1]))) / total
    return math.sqrt(total), cum, share


def instrument_budget(
    chain: Chain,
    floor="VC-C",
    head_f0_hz: float = PAPER_HEAD_F0_HZ,
    head_q: float = DEFAULT_HEAD_Q,
    loop: FeedbackLoop | None = None,
    target_m: float = DEFAULT_TARGET_M,
    band_hz=None,
    freq_range_hz=None,
    freq_hz=None,
    rms_band_hz=None,
    *,
    _stacklevel: int = 2,
) -> InstrumentBudget:
    """Floor → chain → head → gap noise, with the feedback off and (given a loop) on.

    Parameters
    ----------
    chain : Chain
    floor : FloorSpectrum or str
        A floor spectrum, or a criterion name (``"VC-C"``) built over ``freq_range_hz``.
    head_f0_hz, head_q : float
        The head's resonance [Hz] and quality factor [-] (Pohl 1986).
    loop : FeedbackLoop, optional
        An unstable loop is refused (:class:`vis_core.feedback.UnstableLoopError`, naming the
        margin that fails).
    target_m : float
        Gap target [m] (default 1 pm).
    band_hz : (float, float), optional
        Band of the gap and topography rms [Hz]; default the whole grid.
    freq_range_hz : (float, float), optional
        Range of a named floor [Hz] (default 0.5 Hz – 20 kHz); outside it the floor is 0.
    freq_hz : array_like, optional
        Your own grid [Hz] (strictly increasing) instead of the refined default.
    rms_band_hz : (float, float), optional
        Band of the floor and chain-top rms [Hz]; default the floor's valid band.

    Warns
    -----
    RuntimeWarning
        When an element is loaded beyond its linear range or travel (the result's
        ``statics`` says which).
    """
    if not isinstance(chain, Chain):
        raise StackValueError("chain", chain, "a vis_core.Chain")
    f0 = _v.positive_scalar("head_f0_hz", head_f0_hz)
    q = _v.positive_scalar("head_q", head_q)
    target = _v.positive_scalar("target_m", target_m)
    if loop is not None and not isinstance(loop, FeedbackLoop):
        raise StackValueError("loop", loop, "None or a vis_core.FeedbackLoop")
    margins = loop.check_stable() if loop is not None else None
    spectrum = _floor_spectrum(floor, freq_range_hz)
    lo, hi = spectrum.freq_hz[0], spectrum.freq_hz[-1]
    if band_hz is None:
        band = (float(lo), float(hi))
    else:
        band = _range(band_hz)
        if band[0] < lo or band[1] > hi:
            raise StackValueError(
                "band_hz", band_hz, f"a band within the floor spectrum's {number(lo, 6)}–{number(hi, 6)} Hz"
            )
    if rms_band_hz is None:
        valid = spectrum.valid_band_hz or (float(lo), float(hi))  # always set by FloorSpectrum
        rms_band = (max(valid[0], float(lo)), min(valid[1], float(hi)))
    else:
        rms_band = _range(rms_band_hz)
    if freq_hz is None:
        f = _grid(chain, spectrum, f0, q, loop, band + rms_band)
    else:
        f = _v.frequencies("freq_hz", freq_hz)
        if f.size < 2 or np.any(np.diff(f) <= 0):
            raise StackValueError("freq_hz", freq_hz, "at least 2 frequencies in strictly increasing order")
        f = np.unique(np.concatenate([f, band, rms_band]))
        f = f[(f >= lo) & (f <= hi)]
    s_floor = spectrum.resample(f, outside="zero")
    t_chain = chain.transmissibility(f)
    h = head_transfer(f, f0, q)
    with np.errstate(under="ignore"):
        s_top = np.abs(t_chain) ** 2 * s_floor
        s_d = np.abs(h) ** 2 * s_top
    validity = chain.validity()
    fv = validity.lowest_hz
    what = validity.lowest.what + f" ({validity.lowest.label})" if validity.lowest else ""
    floor_rms = float(np.sqrt(band_power(f, s_floor, rms_band)))
    top_rms = float(np.sqrt(band_power(f, s_top, rms_band)))
    off_rms, off_cum, off_share = _band_stats(f, s_d, band, fv)
    kappa = loop.tunnelling_sensitivity_per_m if loop is not None else FeedbackLoop(1.0).tunnelling_sensitivity_per_m
    nan_arr = np.full_like(f, np.nan)
    sens: np.ndarray | None
    comp: np.ndarray | None
    s_on: np.ndarray | None
    s_topo: np.ndarray | None
    if loop is not None:
        sens = loop.sensitivity(f)
        comp = 1.0 - sens
        with np.errstate(under="ignore"):
            s_on = np.abs(sens) ** 2 * s_d
            s_topo = np.abs(comp) ** 2 * s_d
        on_rms, on_cum, on_share = _band_stats(f, s_on, band, fv)
        topo_rms, topo_cum, _ = _band_stats(f, s_topo, band, fv)
        with np.errstate(divide="ignore"):
            margin_on = float(20.0 * np.log10(target / on_rms))
        passes_on = bool(on_rms <= target)
    else:
        sens = comp = s_on = s_topo = None
        on_rms = topo_rms = on_share = margin_on = math.nan
        on_cum = topo_cum = nan_arr
        passes_on = None
    statics = chain_statics(chain)
    if not statics.ok:
        warnings.warn("; ".join(statics.warnings), RuntimeWarning, stacklevel=_stacklevel)
    with np.errstate(divide="ignore"):
        margin_off = float(20.0 * np.log10(target / off_rms))
    return InstrumentBudget(
        freq_hz=f,
        band_hz=band,
        rms_band_hz=rms_band,
        floor_psd=s_floor,
        top_psd=s_top,
        tip_sample_psd=s_d,
        gap_psd_loop_on=s_on,
        topography_psd=s_topo,
        chain_transmissibility=t_chain,
        head_transfer=h,
        sensitivity=sens,
        complementary_sensitivity=comp,
        floor_rms_m=floor_rms,
        top_rms_m=top_rms,
        gap_rms_loop_off_m=off_rms,
        gap_rms_loop_on_m=on_rms,
        topography_rms_m=topo_rms,
        current_noise_loop_off=kappa * off_rms,
        current_noise_loop_on=kappa * on_rms,
        cumulative_gap_loop_off_m=off_cum,
        cumulative_gap_loop_on_m=on_cum,
        cumulative_topography_m=topo_cum,
        target_m=target,
        margin_db_loop_off=margin_off,
        margin_db_loop_on=margin_on,
        passes_loop_off=bool(off_rms <= target),
        passes_loop_on=passes_on,
        validity_limit_hz=fv,
        validity_limit_what=what,
        untrusted_share_loop_off=off_share,
        untrusted_share_loop_on=on_share,
        loop_margins=margins,
        statics=statics,
        floor_label=spectrum.label,
        head_f0_hz=f0,
        head_q=q,
    )
