"""Laboratory |E*| table (calibration target).

Default: the paper's table ("Laboratory |E*| of the reference PFC"):
4 gyratory specimens, each tested on both sides, at 4, 10 and 16 Hz, MPa.

Note: the printed means equal the means of the four specimen rows (to the
MPa), but the printed standard deviations (118 / 148 / 176 MPa) are larger
than the sample std of those rows (84 / 103 / 103 MPa, ddof = 1). Presumably
they are over the eight single-side tests, which the paper does not list.
The default uses the printed values (the band the paper calibrated against);
:meth:`LabTable.from_specimens` gives the row-based alternative.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import ConfigError

#: specimen rows of the paper's table, MPa, columns 4 / 10 / 16 Hz
PAPER_SPECIMENS = np.array(
    [
        [1200.0, 1477.0, 1506.0],
        [1363.0, 1667.0, 1606.0],
        [1367.0, 1669.0, 1738.0],
        [1247.0, 1504.0, 1536.0],
    ]
)
PAPER_FREQUENCIES = (4.0, 10.0, 16.0)
#: the table's printed means and standard deviations, MPa
PAPER_MEAN = (1294.0, 1579.0, 1596.0)
PAPER_STD = (118.0, 148.0, 176.0)


@dataclass(frozen=True)
class LabTable:
    """Laboratory |E*| means and standard deviations per frequency.

    Attributes
    ----------
    frequency : tuple of Hz, strictly increasing
    mean, std : tuples of MPa (std > 0)
    n : number of specimens behind each mean (informational)
    """

    frequency: tuple
    mean: tuple
    std: tuple
    n: int = 0

    def __post_init__(self):
        f = tuple(float(x) for x in self.frequency)
        m = tuple(float(x) for x in self.mean)
        s = tuple(float(x) for x in self.std)
        if len(f) == 0 or not (len(f) == len(m) == len(s)):
            raise ConfigError("lab", (f, m, s), "equal, non-empty lengths of frequency, mean and std")
        if any(b <= a for a, b in zip(f, f[1:])) or f[0] <= 0:
            raise ConfigError("lab.frequency", f, "positive and strictly increasing [Hz]")
        if any(x <= 0 for x in s):
            raise ConfigError("lab.std", s, "> 0 [MPa]")
        if any(not np.isfinite(x) or x <= 0 for x in m):
            raise ConfigError("lab.mean", m, "finite, > 0 [MPa]")
        object.__setattr__(self, "frequency", f)
        object.__setattr__(self, "mean", m)
        object.__setattr__(self, "std", s)

    def mean_at(self, f) -> np.ndarray:
        """Mean [MPa] at frequencies ``f`` [Hz]: linear in log f between table
        rows, constant beyond (Assumption: |E*| of asphalt varies smoothly,
        close to linearly, with log frequency over a decade)."""
        return np.interp(np.log(np.asarray(f, float)), np.log(self.frequency), self.mean)

    def std_at(self, f) -> np.ndarray:
        return np.interp(np.log(np.asarray(f, float)), np.log(self.frequency), self.std)

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame(
            {"frequency_Hz": self.frequency, "mean_MPa": self.mean, "std_MPa": self.std,
             "cov_pct": 100.0 * np.array(self.std) / np.array(self.mean)}
        )

    @classmethod
    def from_specimens(cls, frequency, values) -> "LabTable":
        """From a (n_specimens, n_frequencies) table [MPa]: sample mean and
        sample standard deviation (ddof=1)."""
        v = np.asarray(values, float)
        if v.ndim != 2 or v.shape[1] != len(frequency) or v.shape[0] < 2:
            raise ConfigError("lab.values", v.shape, f"(n >= 2, {len(frequency)}) specimens x frequencies")
        return cls(tuple(frequency), tuple(v.mean(0)), tuple(v.std(0, ddof=1)), n=v.shape[0])

    @classmethod
    def from_mapping(cls, d: dict) -> "LabTable":
        """From ``{"frequency": [...], "mean": [...], "std": [...]}`` (study YAML)."""
        try:
            return cls(tuple(d["frequency"]), tuple(d["mean"]), tuple(d["std"]), int(d.get("n", 0)))
        except (KeyError, TypeError):
            raise ConfigError("lab", d, "a mapping with frequency, mean and std lists") from None


@dataclass(frozen=True)
class LabPoints:
    """Laboratory |E*| at several test temperatures: one row per (temperature, frequency) test condition,
    for drawing and comparing with master curves.

    Attributes
    ----------
    temperature : tuple of degree C
    frequency : tuple of Hz (> 0)
    mean, std : tuples of MPa (mean > 0, std >= 0)
    """

    temperature: tuple
    frequency: tuple
    mean: tuple
    std: tuple

    def __post_init__(self):
        cols = {}
        for name in ("temperature", "frequency", "mean", "std"):
            v = getattr(self, name)
            try:
                cols[name] = tuple(float(x) for x in v)
            except (TypeError, ValueError):
                raise ConfigError(f"lab_points.{name}", v, "a list of numbers") from None
        if len({len(v) for v in cols.values()}) != 1 or not cols["mean"]:
            raise ConfigError("lab_points", {k: len(v) for k, v in cols.items()},
                              "equal, non-empty lengths of temperature, frequency, mean and std")
        checks = {"temperature": (lambda x: np.isfinite(x), "finite temperatures [degree C]"),
                  "frequency": (lambda x: np.isfinite(x) and x > 0, "frequencies > 0 [Hz]"),
                  "mean": (lambda x: np.isfinite(x) and x > 0, "finite, > 0 [MPa]"),
                  "std": (lambda x: np.isfinite(x) and x >= 0, "finite, >= 0 [MPa]")}
        for name, (ok, allowed) in checks.items():
            bad = [x for x in cols[name] if not ok(x)]
            if bad:
                raise ConfigError(f"lab_points.{name}", bad[0], allowed)
            object.__setattr__(self, name, cols[name])

    def reduced_frequency(self, shift) -> np.ndarray:
        """Each point's reduced frequency ``f a_T(T)`` [Hz] at the shift law's reference temperature."""
        return np.asarray(self.frequency) * 10.0 ** np.asarray(shift.log10_aT(np.asarray(self.temperature)), float)

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame({"temperature_C": self.temperature, "frequency_Hz": self.frequency,
                             "mean_MPa": self.mean, "std_MPa": self.std})

    @classmethod
    def from_mapping(cls, d) -> "LabPoints":
        """From ``{"temperature": [...], "frequency": [...], "mean": [...], "std": [...]}`` (degree C, Hz, MPa)."""
        if not isinstance(d, dict) or any(k not in d for k in ("temperature", "frequency", "mean", "std")):
            raise ConfigError("lab_points", d if not isinstance(d, dict) else sorted(d),
                              "a mapping with temperature, frequency, mean and std lists")
        return cls(d["temperature"], d["frequency"], d["mean"], d["std"])


def _yaml_mapping(path, field: str):
    """The content of the YAML file ``path``; ConfigError naming ``field`` when the file does not exist or
    is not YAML."""
    import yaml

    try:
        with open(path) as fh:
            return yaml.safe_load(fh)
    except FileNotFoundError:
        raise ConfigError(field, path, "an existing YAML file") from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ConfigError(field, path, f"a YAML file ({type(exc).__name__})") from None


def lab_points_from_file(path, field: str = "--lab-points") -> LabPoints:
    """Laboratory points at several temperatures from a YAML file (:meth:`LabPoints.from_mapping`);
    ConfigError naming ``field`` when the file does not exist or is not YAML."""
    return LabPoints.from_mapping(_yaml_mapping(path, field))


def lab_from_file(path, field: str = "--lab") -> LabTable:
    """A laboratory table from a YAML file (:meth:`LabTable.from_mapping`);
    ConfigError naming ``field`` when the file does not exist or is not YAML."""
    return LabTable.from_mapping(_yaml_mapping(path, field))


def paper_lab() -> LabTable:
    """The paper's laboratory table as printed (means 1294/1579/1596, std
    118/148/176 MPa at 4/10/16 Hz, 4 specimens)."""
    return LabTable(PAPER_FREQUENCIES, PAPER_MEAN, PAPER_STD, n=4)
