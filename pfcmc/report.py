"""Study report: figures and a Markdown summary of a finished study.

``build_report(results/<study>)`` reads ``results/<study>/<study>.nc`` (or the
single ``*.nc`` there, or a ``.nc`` path) and writes into ``<out>`` (default
``results/<study>/report/``):

* ``report.md``: laboratory table, regressions, multivariate fit, fitted
  distributions, reliability, sensitivity, calibration tables, with links to
* ``fig_*.png``: |E*| against each metric with fits (Figure 11 analogue), CN
  against AV, |E*| per set with the lab band, fitted pdfs of |E*|, AI and FI,
  reliability and convergence curves, calibration surface, a microstructure
  gallery and a stress map.

Sections whose inputs are missing (a metrics-only study has no E_abs; a study
without ``outputs.fields`` has no particle stress) are skipped with a note.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from scipy import stats

from .analysis import calibration as cal_mod
from .analysis import data, distributions, regression, reliability, sensitivity
from .analysis.lab import LabPoints, LabTable, paper_lab
from .errors import ConfigError, StudyError
from .study.store import newer_records

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ReportParams:
    """Report options.

    lab : laboratory table (default: the paper's)
    e_required : required |E*| [MPa]: number, {frequency: value} or None
        (lab mean - std per frequency, see
        :func:`pfcmc.analysis.reliability.default_requirement`)
    frequency : Hz, the frequency of the single-frequency sections
        (pdfs, convergence, sensitivity); nearest study frequency is used
    conf : confidence level of every interval
    target_cov : CoV of P_f for the "samples needed" column
    n_boot : bootstrap resamples (calibration; goodness of fit uses n_boot_gof)
    n_boot_gof : parametric-bootstrap resamples for the KS / AD p-values
    delta : run SALib's delta method (slow: ~seconds per output)
    seed : seed of every bootstrap
    targets : {"particle_AI"|"particle_FI": (family, scipy params)} target
        laws; None (default): the generator calibration's stated default
        targets (:data:`pfcmc.aggregates.fitting.DEFAULT_TARGETS`: AI normal, FI
        log-normal), {} for none
    gallery_size : microstructures in the gallery
    figures : write the figures (False: tables only, fast)
    design_temperature, design_frequency : degree C, Hz: where a master-curve study's
        P(|E*| < E_req) is given (E_req: the ``e_required`` at the nearest laboratory
        frequency)
    lab_points : laboratory |E*| at several temperatures (:class:`pfcmc.analysis.lab.LabPoints`), drawn on
        a master-curve study's curves at their reduced frequencies and compared with them; None: none
    """

    lab: LabTable = field(default_factory=paper_lab)
    e_required: object = None
    frequency: float = 10.0
    conf: float = 0.95
    target_cov: float = 0.1
    n_boot: int = 200
    n_boot_gof: int = 0
    delta: bool = True
    seed: int = 0
    targets: dict | None = None
    gallery_size: int = 4
    figures: bool = True
    design_temperature: float = 21.1
    design_frequency: float = 10.0
    lab_points: LabPoints | None = None

    def __post_init__(self):
        if not (0 < self.conf < 1):
            raise ConfigError("report.conf", self.conf, "0 < conf < 1")
        if not self.target_cov > 0:
            raise ConfigError("report.target_cov", self.target_cov, "> 0")
        if self.n_boot < 0 or self.n_boot_gof < 0:
            raise ConfigError("report.n_boot", (self.n_boot, self.n_boot_gof), ">= 0")
        if not self.frequency > 0:
            raise ConfigError("report.frequency", self.frequency, "> 0 [Hz]")
        for k, v in (self.targets or {}).items():
            if k not in ("particle_AI", "particle_FI") or v[0] not in distributions.FAMILIES:
                raise ConfigError(f"report.targets.{k}", v, f"(family in {sorted(distributions.FAMILIES)}, params) "
                                  "for particle_AI / particle_FI")


def find_dataset(path) -> Path:
    """The study netCDF for a results folder (``<dir>/<dir name>.nc`` or its
    only ``*.nc``) or a ``.nc`` path."""
    p = Path(path)
    if p.is_file():
        return p
    if not p.is_dir():
        raise StudyError(f"no study result at {p} (expected a results folder or a .nc file)")
    named = p / f"{p.name}.nc"
    if named.exists():
        return named
    ncs = sorted(p.glob("*.nc"))
    if len(ncs) == 1:
        return ncs[0]
    raise StudyError(f"{p}: expected {named.name} or exactly one *.nc, found {[n.name for n in ncs]}")


def shape_targets(targets) -> dict:
    """Target laws {variable: (family, scipy params)}; None -> the generator
    calibration's defaults (:data:`pfcmc.aggregates.fitting.DEFAULT_TARGETS`) when
    that module is available."""
    if targets is not None:
        return dict(targets)
    try:
        from .aggregates.fitting import DEFAULT_TARGETS as t
    except ImportError:  # pragma: no cover - generator calibration not installed
        return {}
    return {"particle_AI": ("normal", (t.ai_mean, t.ai_std)),
            "particle_FI": ("lognormal", (t.fi_sigma, 0.0, t.fi_median))}


def markdown_table(df: pd.DataFrame, floatfmt=".4g") -> str:
    """A DataFrame as a Markdown table, ``_(none)_`` when empty: the one table writer of the reports and
    of the paper, window and set tables."""
    if df is None or len(df) == 0:
        return "_(none)_"
    return df.to_markdown(index=False, floatfmt=floatfmt)


def study_line(ds: xr.Dataset) -> str:
    """One line naming the study, its sets and replicates, done / failed counts, window, preset and commit."""
    import yaml

    try:
        st = yaml.safe_load(ds.attrs.get("study", "")) or {}
    except yaml.YAMLError:
        st = {}
    dep, fem = st.get("deposition", {}) or {}, st.get("fem", {}) or {}
    mask = np.asarray(data.done_mask(ds).values, bool)
    status = np.asarray(ds["status"].values).astype(str) if "status" in ds.variables else np.full(mask.shape, "done")
    parts = [f"study `{st.get('name', '?')}`", f"{mask.shape[0]} parameter sets x {mask.shape[1]} replicates",
             f"{int(mask.sum())} done, {int((status == 'failed').sum())} failed"]
    if dep.get("window"):
        parts.append(f"window {dep['window'][0]:g} x {dep['window'][1]:g} mm")
    if fem.get("preset"):
        parts.append(f"preset {fem['preset']}, plane {fem.get('plane', '?')}")
    if ds.attrs.get("git_commit"):
        parts.append(f"computed at commit {str(ds.attrs['git_commit'])[:10]}")
    return "; ".join(parts)


def _save(fig, out: Path, name: str, lines: list, caption: str):
    from .plots import report as plots

    p = out / f"{name}.png"
    fig.savefig(p, dpi=100)
    plots.close(fig)
    lines += [f"![{caption}]({p.name})", ""]
    return p


def load_result(nc) -> xr.Dataset:
    """The Dataset of a study netCDF file, or a ConfigError naming the file when it cannot be read
    (truncated, not netCDF)."""
    try:
        ds = xr.load_dataset(nc)
    except (OSError, ValueError, RuntimeError) as exc:
        raise ConfigError("result", str(nc), f"a study netCDF file written by `pfcmc run`, readable "
                          f"({type(exc).__name__}: {exc})") from None
    missing = [v for v in ("set", "replicate", "status") if v not in ds.variables]
    if missing:
        raise ConfigError("result", str(nc), f"a study netCDF file written by `pfcmc run` (no {', '.join(missing)})")
    return ds


def build_report(path, out=None, params: ReportParams | None = None) -> Path:
    """Write the report of the study at ``path``; returns the Markdown path."""
    params = ReportParams() if params is None else params
    nc = find_dataset(path)
    ds = load_result(nc)
    out = Path(out) if out is not None else nc.parent / "report"
    out.mkdir(parents=True, exist_ok=True)
    notes = []
    n = newer_records(nc.parent, nc)
    if n:
        study = nc.parent / "study.yaml"
        rerun = f"`pfcmc run {study} --out {nc.parent}`" if study.exists() else "`pfcmc run` on the study"
        notes.append(f"**Out of date:** {n} sample record(s) in `{nc.parent / 'samples'}` are newer than this "
                     f"dataset (a run stopped before it assembled them); {rerun} brings it up to date.")
        log.warning("%s: %d sample records are newer than the dataset; %s brings it up to date", nc, n,
                    rerun.strip("`"))
    return write_report(ds, out, params, source=nc, notes=notes)


class _Sections:
    """What every section of :func:`write_report` reads and appends to: the Dataset, the parameters, the
    Markdown lines ``L`` and the figures written so far."""

    def __init__(self, ds: xr.Dataset, params: ReportParams, out: Path, L: list):
        self.ds, self.params, self.out, self.L = ds, params, out, L
        self.figs: list[Path] = []
        self.mask = data.done_mask(ds).values
        self.params_v = data.varied_parameters(ds)
        self.have_E = data.has(ds, "E_abs")
        self.f_main = data.nearest_frequency(ds, params.frequency) if data.frequencies(ds).size else None

    def fig(self, make, fname: str, caption: str) -> None:
        if self.params.figures:
            self.figs.append(_save(make(), self.out, fname, self.L, caption))


def _plots():
    """pfcmc.plots.report, imported (with matplotlib) only when a figure is drawn."""
    from .plots import report as mod

    return mod


def _samples_section(w: _Sections) -> None:
    """Samples that are not done, with their reasons."""
    ds = w.ds
    L = w.L
    mask = w.mask
    if "status" in ds.variables and not mask.all():
        st = pd.DataFrame({"status": ds["status"].values.astype(str).ravel(),
                           "reason": (ds["reason"].values.astype(str).ravel() if "reason" in ds.variables
                                      else np.full(mask.size, ""))})
        st["reason"] = st["reason"].str.slice(0, 120)
        L += ["## Samples not done", "", markdown_table(st[st.status != "done"].value_counts().rename("count").reset_index()), ""]
    flagged = _flagged_samples(ds, mask)
    if len(flagged):
        L += ["## Done samples with a flag", "",
              "Kept in every analysis, but read them knowing why: a pile that hit the time cap unsettled "
              "(deposition.on_unsettled: keep), or metrics that are NaN with their reason.", "",
              markdown_table(flagged), ""]


def _flagged_samples(ds: xr.Dataset, mask: np.ndarray) -> pd.DataFrame:
    """Done samples whose pile did not settle or whose record gives a reason: set, replicate, flag."""
    rows = []
    settled = ds["deposit_settled"].values if "deposit_settled" in ds.data_vars else np.ones(mask.shape)
    reason = ds["reason"].values.astype(str) if "reason" in ds.variables else np.full(mask.shape, "")
    for i, r in zip(*np.nonzero(mask)):
        flags = []
        if settled[i, r] == 0:
            flags.append("pile hit the time cap unsettled")
        if reason[i, r]:
            flags.append(reason[i, r][:120])
        if flags:
            rows.append({"set": int(i), "replicate": int(r), "flag": "; ".join(flags)})
    return pd.DataFrame(rows)


def _sets_section(w: _Sections) -> None:
    """The parameter sets and the laboratory table."""
    ds = w.ds
    params = w.params
    L = w.L
    L += ["## Parameter sets", "", markdown_table(data.set_table(ds)), ""]
    L += ["## Laboratory |E*| (calibration target)", "", markdown_table(params.lab.to_frame()), ""]


def _regressions_section(w: _Sections) -> None:
    """OLS regressions of |E*| and CN on the metrics."""
    ds = w.ds
    params = w.params
    L = w.L
    have_E = w.have_E
    _fig = w.fig
    plots = _plots
    L += ["## Regressions (OLS, per frequency)", ""]
    reg = regression.paper_regressions(ds, params.conf)
    if not have_E:
        L += ["_No |E*| in this study (metrics only, or no done sample has a modulus): |E*| regressions, "
              "distributions, reliability and calibration are skipped._", ""]
    if len(reg):
        cols = ["frequency", "response", "predictor", "slope", "slope_lo", "slope_hi", "slope_units",
                "intercept", "r2", "p_value", "n"]
        L += [f"Intervals: {100 * params.conf:g} % (t quantiles).", "", markdown_table(reg[cols]), ""]
        if have_E:
            _fig(lambda: plots().modulus_vs_metrics(ds, reg), "fig_modulus_vs_metrics", "|E*| against metrics")
        if data.has(ds, "AV") and data.has(ds, "CN"):
            _fig(lambda: plots().cn_vs_av(ds, reg), "fig_cn_vs_av", "CN against AV")
    else:
        L += ["_Not enough samples with varying metrics for a regression._", ""]
    if have_E:
        mv = regression.multivariate_table(ds, conf=params.conf)
        if len(mv):
            L += ["### Multivariate fit of |E*| on all metrics", "", markdown_table(mv), ""]


def _distributions_section(w: _Sections) -> None:
    """Fitted distributions of |E*| and of the stones' AI and FI."""
    ds = w.ds
    params = w.params
    L = w.L
    have_E = w.have_E
    f_main = w.f_main
    _fig = w.fig
    plots = _plots
    L += ["## Fitted distributions", "",
          "AIC ranks the families (smaller is better). KS / AD p-values with fitted parameters are optimistic; "
          "`*_p_boot` are parametric-bootstrap p-values when computed.", ""]
    if have_E:
        mf = distributions.modulus_fits(ds, f_main, n_boot=params.n_boot_gof, seed=params.seed)
        L += [f"### |E*| at {f_main:g} Hz (per set with >= 5 samples, and all sets pooled)", "", markdown_table(mf), ""]
        allx = np.concatenate(list(data.modulus_samples(ds, f_main).values()))
        if allx.size >= 3 and np.ptp(allx) > 0:
            _fig(lambda: plots().fitted_pdfs(allx, data.label(ds, "E_abs"), f"|E*| at {f_main:g} Hz, all sets"),
                 "fig_modulus_pdf", "fitted pdfs of |E*|")
        _fig(lambda: plots().modulus_by_set(ds, params.lab), "fig_modulus_by_set", "|E*| per set")
        if any(x.size >= 5 for x in data.modulus_samples(ds, f_main).values()):
            _fig(lambda: plots().modulus_pdfs_by_set(ds, f_main, 5, params.lab), "fig_modulus_pdf_by_set",
                 "fitted pdf of |E*| per set")
    sf = distributions.shape_fits(ds, n_boot=params.n_boot_gof, seed=params.seed)
    if len(sf):
        L += ["### Generated aggregates: AI and FI", "", markdown_table(sf), ""]
        targets = shape_targets(params.targets)
        rows = []
        for v in ("particle_AI", "particle_FI"):
            x = data.particle_values(ds, v)
            if x.size >= 3 and np.ptp(x) > 0:
                tg = []
                if v in targets:
                    fam, pr = targets[v]
                    dist = distributions.FAMILIES[fam][0](*pr)
                    tg = [(f"{fam}", dist)]
                    ks = stats.kstest(x, dist.cdf)
                    rows.append({"variable": v, "target": fam, "target_params": ", ".join(f"{p:.4g}" for p in pr),
                                 "n": x.size, "sample_mean": x.mean(), "target_mean": dist.mean(),
                                 "sample_sd": x.std(ddof=1), "target_sd": dist.std(),
                                 "ks_stat": ks.statistic, "ks_p": ks.pvalue})
                _fig(lambda: plots().fitted_pdfs(x, data.label(ds, v), f"generated aggregates, n = {x.size}", targets=tg),
                     f"fig_{v}", v)
        if rows:
            L += ["Against the target laws (fully specified, so the one-sample KS p-value is exact; each generated "
                  "aggregate counted once):", "",
                  markdown_table(pd.DataFrame(rows)), ""]
        else:
            L += ["_No target AI/FI laws._", ""]
    else:
        L += ["_No per-particle AI / FI in this study._", ""]


def _reliability_section(w: _Sections) -> None:
    """Failure probabilities and the Monte Carlo convergence."""
    ds = w.ds
    params = w.params
    L = w.L
    have_E = w.have_E
    f_main = w.f_main
    _fig = w.fig
    plots = _plots
    if have_E:
        L += ["## Reliability", ""]
        rel = reliability.reliability_table(ds, params.e_required, params.conf, params.target_cov)
        L += ["P_f = P(|E*| < E_req) per set (empirical, Clopper-Pearson interval) and from the AIC-best law; "
              "beta = -Phi^-1(P_f); `n_needed` = samples for a CoV of P_f of "
              f"{params.target_cov:g}. E_req default: laboratory mean - std per frequency.", "",
              markdown_table(rel), ""]
        if (rel.k == 0).any():
            L += ["_Where no sample failed (k = 0), P_f = 0, beta = inf and the CoV is undefined; the "
                  "Clopper-Pearson upper bound (about 3/n at 95 %) is what the data support._", ""]
        _fig(lambda: plots().reliability(rel, ds), "fig_reliability", "P_f per set")
        samples = data.sample_table(ds, frequency=f_main)
        e_req = float(rel[(rel.frequency == f_main)].e_required.iloc[0])
        conv = reliability.convergence(samples["E_abs"].to_numpy(float), e_req, params.conf)
        last = conv.iloc[-1]
        L += [f"Convergence at {f_main:g} Hz over all {int(last.n)} done samples: mean |E*| {last['mean']:.0f} MPa "
              f"[{last.mean_lo:.0f}, {last.mean_hi:.0f}], P_f {last.pf:.3g} [{last.pf_lo:.3g}, {last.pf_hi:.3g}], "
              f"CoV of P_f {last['cov']:.3g}."]
        if int(last.n) >= 2:
            L[-1] += (" Samples for a mean within +-2 % at "
                      f"{100 * params.conf:g} %: {reliability.samples_for_mean(samples['E_abs'], 0.02, params.conf):.0f}.")
        L += [""]
        _fig(lambda: plots().convergence(conv, e_req, f"all done samples in set-major order, {f_main:g} Hz"),
             "fig_convergence", "Monte Carlo convergence")


def _sensitivity_section(w: _Sections) -> None:
    """Sensitivity of |E*| to the study parameters."""
    ds = w.ds
    params = w.params
    L = w.L
    params_v = w.params_v
    f_main = w.f_main
    if params_v:
        L += ["## Sensitivity to the study parameters (given data)", "",
              "S: grouped first-order variance index Var(E[Y|X])/Var(Y); epsilon2: its noise-corrected ANOVA "
              "version; delta / S1_delta: SALib delta method (NaN with a note on small samples).", ""]
        if not params.delta:
            L += ["_SALib delta method not run (delta=False)._", ""]
        sens = sensitivity.sensitivity_table(ds, frequency=f_main, seed=params.seed, delta=params.delta)
        L += [markdown_table(sens), ""]


def _calibration_section(w: _Sections) -> None:
    """Agreement with the laboratory and the calibrated parameters."""
    ds = w.ds
    params = w.params
    L = w.L
    params_v = w.params_v
    have_E = w.have_E
    _fig = w.fig
    plots = _plots
    if have_E:
        L += ["## Calibration to the laboratory |E*|", ""]
        try:
            ag = cal_mod.agreement_table(ds, params.lab, primary=params.frequency)
            L += ["Sets ranked by agreement: inside lab mean +- std at every frequency first, then mean z^2.", "",
                  markdown_table(ag), ""]
            if params_v:
                c = cal_mod.calibrate(ds, params.lab, n_boot=params.n_boot, seed=params.seed)
                L += [f"Quadratic response surface per frequency; best parameters minimise the surrogate misfit; "
                      f"{100 * c.conf:g} % replicate-bootstrap interval ({len(c.boot)} resamples).", "",
                      markdown_table(c.table()), "",
                      "Surrogate |E*| at the best pair: " + ", ".join(f"{k:g} Hz: {v:.0f} MPa" for k, v in c.predicted.items())
                      + f"; misfit {c.misfit:.3g}; inside the lab band at every frequency: {c.inside_all}.", ""]
                if c.on_boundary:
                    L += [f"_Best value on the edge of the tested range for {', '.join(c.on_boundary)}: the surrogate "
                          "is not extrapolated; the optimum may lie outside - widen the range._", ""]
                _fig(lambda: plots().calibration(c, ag, ds), "fig_calibration", "calibration")
        except ConfigError as exc:
            L += [f"_Calibration skipped: {exc}_", ""]


def _pictures_section(w: _Sections) -> None:
    """A microstructure gallery and a stress map."""
    ds = w.ds
    params = w.params
    L = w.L
    mask = w.mask
    _fig = w.fig
    plots = _plots
    L += ["## Microstructures", ""]
    done = list(zip(*np.nonzero(mask)))
    if done and data.sample_outlines(ds, int(done[0][0]), int(done[0][1]))[0]:
        pick = [done[i] for i in np.unique(np.linspace(0, len(done) - 1, min(params.gallery_size, len(done))).astype(int))]
        pick = [(int(s), int(r)) for s, r in pick]
        _fig(lambda: plots().gallery(ds, pick), "fig_gallery", "microstructure gallery")
        if data.has(ds, "particle_stress"):
            s, r = pick[0]
            _fig(lambda: plots().stress_map(ds, s, r), "fig_stress_map", "stress map")
        else:
            L += ["_No particle stress in this study (outputs.fields false): no stress map._", ""]
    else:
        L += ["_No particle outlines in this study: no gallery._", ""]


def _master_curve_section(w: _Sections, full: xr.Dataset) -> None:
    """Master curves: the fitted sigmoid per set (parameters over the replicates), the design table at every
    (temperature, frequency) written as CSV, P(|E*| < E_req) at the design temperature and frequency, and
    the figure of the curves with their FE points."""
    from .analysis import mastercurve as mc
    from .fem.shift import shift_from
    from .study.schema import parse_study

    L, params = w.L, w.params
    st = parse_study(yaml_load(full.attrs["study"]))
    shift = shift_from(st.fem.shift)
    L += ["## Master curves", "",
          "log10 |E*| = delta + alpha / (1 + exp(beta + gamma log10 f_r)), fitted per sample by least squares on its "
          f"FE points; shift factor {shift}.", ""]
    rows = []
    for i in range(full.sizes["set"]):
        row = {"set": i}
        for p in (*mc.PARAMS, "rmse"):
            v = full[f"master_{p}"].isel(set=i).values
            v = v[np.isfinite(v)]
            row[f"{p}_mean"] = float(v.mean()) if len(v) else np.nan
            row[f"{p}_std"] = float(v.std(ddof=1)) if len(v) > 1 else np.nan
        rows.append(row)
    L += ["Parameters over the replicates (mean, std; delta and alpha in log10 MPa, rmse the fit's residual):", "",
          markdown_table(pd.DataFrame(rows)), ""]
    T, f = st.fem.temperature_list, st.fem.frequencies
    for i in range(full.sizes["set"]):
        tab = mc.design_table(full, T, f, shift, set_index=i)
        csv = w.out / f"design_table_set{i}.csv"
        with open(csv, "w") as fh:
            fh.write(f"# pfcmc master-curve |E*| of parameter set {i} over {tab['n'].iloc[0]} replicates; "
                     "temperature_C [degree C], frequency_Hz and reduced_frequency_Hz [Hz], E_* [MPa]\n")
            tab.to_csv(fh, index=False, float_format="%.6g")
        L += [f"Design table of set {i}: `{csv.name}` (|E*| at every test temperature and frequency, MPa: mean, "
              "std and percentiles over the replicates' fitted curves).", ""]
    from .analysis.reliability import default_requirement

    req = params.e_required if params.e_required is not None else default_requirement(w.ds, params.lab)
    e_req = float(req) if np.isscalar(req) else float(req[min(req, key=lambda k: abs(k - params.design_frequency))])
    pf = []
    for i in range(full.sizes["set"]):
        at = (full, params.design_temperature, params.design_frequency, e_req, shift, i, params.conf)
        row = {"set": i, "temperature_C": params.design_temperature, "frequency_Hz": params.design_frequency,
               "E_required_MPa": e_req, **mc.failure_probability(*at)}
        try:
            fitted = mc.fitted_failure_probability(*at, n_boot=params.n_boot, seed=params.seed)
            row.update({k: v for k, v in fitted.items() if k != "n"})
        except ConfigError:  # fewer fitted curves than the normal's parameters need
            row.update(pf_fit=np.nan, pf_fit_lo=np.nan, pf_fit_hi=np.nan)
        pf.append(row)
    L += [f"P(|E*| < E_req) at {params.design_temperature:g} C and {params.design_frequency:g} Hz: `pf` counts the "
          f"replicates' curves below E_req (Clopper-Pearson {100 * params.conf:g} % interval); `pf_fit` draws curves "
          "from a multivariate normal fitted to their four parameters (bootstrap interval over the replicates; "
          "NaN with fewer than five fitted curves):", "", markdown_table(pd.DataFrame(pf)), ""]
    if params.lab_points is not None:
        L += _lab_points_table(full, params.lab_points, shift)
    w.fig(lambda: _plots().master_curves(full, params.lab_points, shift), "fig_master_curves", "master curves")


def _lab_points_table(full: xr.Dataset, points: LabPoints, shift) -> list[str]:
    """The laboratory points at their reduced frequencies against each set's median fitted curve there:
    the curve's |E*|, its difference to the lab mean and, where the lab gives a spread, z = (FE - lab) / std."""
    from .analysis import mastercurve as mc

    c = mc.curves(full)
    fr = points.reduced_frequency(shift)
    tab = points.to_frame()
    tab["reduced_frequency_Hz"] = fr
    for i in range(full.sizes["set"]):
        ok = np.isfinite(c["delta"][i])
        if not ok.any():
            continue
        E = np.median(mc.set_moduli(c, i, fr), axis=0)
        tab[f"set{i}_E_MPa"] = E
        tab[f"set{i}_diff_pct"] = 100.0 * (E - tab["mean_MPa"]) / tab["mean_MPa"]
        std = tab["std_MPa"].to_numpy()
        tab[f"set{i}_z"] = np.where(std > 0, (E - tab["mean_MPa"]) / np.where(std > 0, std, 1.0), np.nan)
    return ["Laboratory points at their reduced frequencies (the study's shift law) against the median of each "
            "set's fitted curves (E in MPa; diff in % of the lab mean; z in lab standard deviations):", "",
            markdown_table(tab), ""]


def yaml_load(text: str):
    import yaml

    return yaml.safe_load(text)


def write_report(ds: xr.Dataset, out, params: ReportParams | None = None, source=None, notes=()) -> Path:
    """Report of an in-memory study Dataset into folder ``out``: one section after the other (``notes``:
    Markdown paragraphs put first, such as a warning that the dataset is out of date)."""
    params = ReportParams() if params is None else params
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    name = ds.attrs.get("study_name", Path(str(source)).stem if source else "study")
    L: list[str] = [f"# Report: {name}", ""]
    for note in notes:
        L += [note, ""]
    full = ds
    if "temperature" in ds.dims:  # a master-curve study: the other sections read the reference temperature
        ds = data.reference_temperature(ds)
    w = _Sections(ds, params, out, L)
    L += [f"Source: `{source}`; pfcmc {ds.attrs.get('pfcmc_version', '?')}, seed {ds.attrs.get('seed', '?')}.",
          f"Samples done: {int(w.mask.sum())} of {w.mask.size} ({ds.sizes.get('set', 0)} sets x "
          f"{ds.sizes.get('replicate', 0)} replicates). Only done samples enter the analyses.", ""]
    if "temperature" in full.dims:
        L += [f"Master-curve study: the sections before the last read the {float(ds.attrs['reference_temperature']):g} C "
              "slice (the mortar's reference temperature); the last one, every temperature.", ""]
    for section in (_samples_section, _sets_section, _regressions_section, _distributions_section,
                    _reliability_section, _sensitivity_section, _calibration_section, _pictures_section):
        section(w)
    if "temperature" in full.dims:
        _master_curve_section(w, full)
    md = out / "report.md"
    md.write_text("\n".join(L))
    log.info("report: %s (%d figures)", md, len(w.figs))
    return md
