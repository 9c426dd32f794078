"""Grain size distributions for poured packings: monodisperse, uniform, normal, lognormal, or from a file.

Every value is a grain *diameter* in metres. Normal and lognormal samples are truncated to mean +- 3 SD (and
to at least a tenth of the mean) by redrawing, so that the largest grain, which sets the neighbour cutoff and the lattice
the grains start from, stays bounded.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

KINDS = ("mono", "uniform", "normal", "lognormal", "file")


@dataclass(frozen=True)
class SizeDistribution:
    """A diameter distribution [m].

    kind : one of ``mono``, ``uniform`` (a, b = lo, hi), ``normal`` and ``lognormal`` (a, b = mean, SD of the
    diameter), ``file`` (``values`` read from ``path``).

    Examples
    --------
    >>> sd = SizeDistribution.parse("uniform:2e-3,2.6e-3")
    >>> sd.max_diameter
    0.0026
    >>> d = sd.sample(100, np.random.default_rng(1))
    >>> bool(d.min() >= 2e-3 and d.max() <= 2.6e-3)
    True
    """

    kind: str
    a: float = 0.0
    b: float = 0.0
    path: str | None = None
    values: tuple = ()

    @classmethod
    def parse(cls, text: str | None, diameter: float | None = None) -> "SizeDistribution":
        """``None`` (monodisperse ``diameter``), ``uniform:LO,HI``, ``normal:MEAN,SD``, ``lognormal:MEAN,SD``
        or ``file:PATH`` (one diameter [m] per line, ``#`` comments)."""
        if text is None or text.strip().lower() in ("", "mono", "monodisperse"):
            if diameter is None:
                raise InputError("give --diameter D (or a --size-distribution)", field="diameter")
            d = float(diameter)
            if not np.isfinite(d) or d <= 0:
                raise InputError(f"--diameter must be positive, got {diameter!r}", field="diameter", value=diameter)
            return cls("mono", d, 0.0)
        kind, sep, rest = text.partition(":")
        kind = kind.strip().lower()
        if not sep or kind not in KINDS[1:]:
            raise InputError(f"--size-distribution {text!r}: use uniform:LO,HI, normal:MEAN,SD, lognormal:MEAN,SD "
                             "or file:PATH (diameters in m)", field="size_distribution", value=text)
        if kind == "file":
            return cls._from_file(rest.strip())
        try:
            a, b = (float(v) for v in rest.split(","))
        except ValueError:
            raise InputError(f"--size-distribution {text!r}: {kind} needs two numbers, e.g. {kind}:2e-3,3e-4",
                             field="size_distribution", value=text) from None
        if not (np.isfinite(a) and np.isfinite(b)) or a <= 0 or b < 0:
            raise InputError(f"--size-distribution {text!r}: values must be positive and finite",
                             field="size_distribution", value=text)
        if kind == "uniform" and not b > a:
            raise InputError(f"--size-distribution {text!r}: uniform needs LO < HI", field="size_distribution",
                             value=text)
        if kind == "normal" and b >= a / 3.0:
            raise InputError(f"--size-distribution {text!r}: SD must be below MEAN/3 so that diameters stay "
                             "positive within 3 SD", field="size_distribution", value=text)
        return cls(kind, a, b)

    @classmethod
    def _from_file(cls, path: str) -> "SizeDistribution":
        p = Path(path)
        try:
            lines = p.read_text().splitlines()
        except OSError as exc:
            raise InputError(f"cannot read the diameters file: {exc}", field="size_distribution", path=p) from None
        vals = []
        for k, ln in enumerate(lines, 1):
            ln = ln.split("#", 1)[0].replace(",", " ").strip()
            if not ln:
                continue
            try:
                v = float(ln.split()[0])
            except ValueError:
                raise InputError(f"line {k}: {ln!r} is not a diameter", field="size_distribution", path=p) from None
            if not np.isfinite(v) or v <= 0:
                raise InputError(f"line {k}: diameter must be positive, got {v}", field="size_distribution",
                                 value=v, path=p)
            vals.append(v)
        if not vals:
            raise InputError("the diameters file holds no values", field="size_distribution", path=p)
        return cls("file", path=str(p), values=tuple(vals))

    # ------------------------------------------------------------------ properties
    @property
    def max_diameter(self) -> float:
        """Largest diameter a sample can hold [m]."""
        if self.kind == "mono":
            return self.a
        if self.kind == "uniform":
            return self.b
        if self.kind == "normal":
            return self.a + 3.0 * self.b
        if self.kind == "lognormal":
            return self.a + 3.0 * self.b
        return max(self.values)

    @property
    def min_diameter(self) -> float:
        """Smallest diameter a sample can hold [m] (sets the time step)."""
        if self.kind == "mono":
            return self.a
        if self.kind == "uniform":
            return self.a
        if self.kind in ("normal", "lognormal"):
            return max(self.a - 3.0 * self.b, 0.1 * self.a)
        return min(self.values)

    @property
    def mean_diameter(self) -> float:
        if self.kind in ("mono", "normal", "lognormal"):
            return self.a
        if self.kind == "uniform":
            return 0.5 * (self.a + self.b)
        return float(np.mean(self.values))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` diameters [m]; for ``file``, n must equal the number of values (they are shuffled)."""
        if self.kind == "mono":
            return np.full(n, self.a)
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b, n)
        if self.kind == "file":
            if n != len(self.values):
                raise InputError(f"the diameters file {self.path} holds {len(self.values)} values, but --grains is "
                                 f"{n}; omit --grains or make them agree", field="grains", value=n)
            return rng.permutation(np.asarray(self.values, dtype=np.float64))
        lo, hi = self.min_diameter, self.max_diameter
        if self.kind == "normal":
            draw = lambda k: rng.normal(self.a, self.b, k)  # noqa: E731
        else:
            # Lognormal with the given mean and SD of the diameter itself.
            s2 = np.log1p((self.b / self.a) ** 2)
            mu = np.log(self.a) - 0.5 * s2
            draw = lambda k: rng.lognormal(mu, np.sqrt(s2), k)  # noqa: E731
        out = draw(n)
        bad = (out <= lo) | (out >= hi) | (out <= 0)
        while np.any(bad):
            out[bad] = draw(int(bad.sum()))
            bad = (out <= lo) | (out >= hi) | (out <= 0)
        return out

    def describe(self) -> str:
        if self.kind == "mono":
            return f"mono:{self.a:g}"
        if self.kind == "file":
            return f"file:{self.path}"
        return f"{self.kind}:{self.a:g},{self.b:g}"
