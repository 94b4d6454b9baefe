"""The online part of TOC: the function ``f(h) -> r`` fitted on the offline sweep.

Dissertation §2.3.4: a K-nearest-neighbour lookup with ``K = 1`` over the
``(h, r)`` pairs of the sweep; given the observed uncontrollable parameters
``h`` (where the person is) it returns the configurations optimized for the
nearest sample. The original service likewise looked stored configurations up
instead of optimizing online (original_system.md §8).

Distances are plain Euclidean over the raw values, metres for offsets and
radians for the yaw, with no feature scaling: over the sweep ranges (±0.15 m,
±15 deg = ±0.26 rad) the axes have comparable spans, and one radian of the
person's yaw moves the head by roughly the half metre it sits from the turning
axis, so a metre and a radian weigh about the same.

Follows the scikit-learn estimator contract: ``__init__`` stores hyperparameters
only, :meth:`ConfigLookup.fit` returns ``self`` and sets the ``*_`` attributes,
:meth:`ConfigLookup.predict` refuses when unfitted; :meth:`ConfigLookup.save`
writes JSON (never pickle) with the package version.

A lookup fitted on a store carries the store's :class:`~taskcentric.digest.Problem`
and the room's configuration bounds; the file carries a ``checksum`` of everything
else in it: a SHA-256 in a file users share (``toc build --out``), an HMAC-SHA256
under the installation's key (:mod:`taskcentric.cache_key`) in a cache, which
nobody without the key can recompute after an edit. :meth:`ConfigLookup.load`
refuses a file whose checksum does not match (edited by hand or damaged), one
built for another problem than the caller asks for (``problem=``: a lookup copied
under another cache name), one built for a task, room, person or robot that now
reads differently or by another taskcentric version (saying what differs), and
one whose configurations are non-finite or outside the recorded bounds: ``toc
query`` and the bedside system never answer from it.
"""

from __future__ import annotations

import hmac
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError
from sklearn.neighbors import KDTree

from taskcentric import __version__
from taskcentric.digest import (
    Problem,
    ProblemMismatchError,
    current_problem,
    differences,
    keyed_digest,
    text_digest,
)
from taskcentric.errors import InvalidInputError, ModelFileError, TaskcentricError
from taskcentric.toc.result import parse_configs
from taskcentric.toc.store import ResultStore

FORMAT = "taskcentric.config_lookup"
FORMAT_VERSION = 2  # 2: problem, bounds and checksum
# what to do about a damaged lookup, and about one built for other inputs
REBUILD = ("rebuild it with the same 'taskcentric toc build' command (its store keeps the "
           "finished samples)")
REBUILD_OTHER = "rebuild it with 'taskcentric toc build' and another --store"


class ConfigLookup(BaseEstimator):
    """Nearest-sample lookup of TOC results.

    Args:
        n_neighbors: how many nearest samples to consider. With 1 (the
            dissertation's 1-NN) the nearest sample's result is returned; with more,
            the best-scoring result among them.

    Fitted attributes: ``feature_names_`` (the uncontrollable parameter names,
    the columns of ``X``), ``X_`` ``(n_samples, n_features)`` [m, rad],
    ``results_`` (one result dict per row), ``meta_`` (what the sweep was for, in
    words), ``problem_`` (its :class:`~taskcentric.digest.Problem`, or None),
    ``bounds_`` (parameter -> (lo, hi) [m, rad] every result's configurations lie
    in, or None), ``nn_`` (the :class:`~sklearn.neighbors.KDTree` index).
    """

    def __init__(self, n_neighbors: int = 1) -> None:
        self.n_neighbors = n_neighbors

    # ------------------------------------------------------------------ fit
    def fit(
        self,
        X: ArrayLike,
        y: Sequence[Mapping[str, Any]],
        *,
        feature_names: Sequence[str] | None = None,
        meta: Mapping[str, Any] | None = None,
        problem: Problem | None = None,
        bounds: Mapping[str, tuple[float, float]] | None = None,
    ) -> ConfigLookup:
        """Index samples ``X`` ``(n, d)`` with their result dicts ``y``; returns self.

        With ``bounds`` (parameter -> (lo, hi) [m, rad]) every result's ``configs``
        must be finite and within them (``InvalidInputError`` naming the field).
        """
        k = self.n_neighbors
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
            raise InvalidInputError("n_neighbors", k, "a whole number >= 1")
        X_arr = np.asarray(X, dtype=float)
        if X_arr.ndim != 2 or X_arr.shape[0] == 0:
            raise InvalidInputError("X", f"shape {X_arr.shape}", "a (n_samples, n_features) array")
        if not np.all(np.isfinite(X_arr)):
            raise InvalidInputError("X", "non-finite values", "finite uncontrollable values")
        results = [dict(r) for r in y]
        if len(results) != X_arr.shape[0]:
            raise InvalidInputError(
                "y", f"{len(results)} results", f"{X_arr.shape[0]} (one per row of X)"
            )
        if bounds is not None:
            bounds = {str(n): (float(lo), float(hi)) for n, (lo, hi) in bounds.items()}
            for i, r in enumerate(results):
                parse_configs(r.get("configs"), bounds, where=f"results[{i}].configs")
        if k > X_arr.shape[0]:
            raise InvalidInputError("n_neighbors", k, f"at most the {X_arr.shape[0]} samples")
        names = (
            [str(n) for n in feature_names]
            if feature_names is not None
            else [f"x{i}" for i in range(X_arr.shape[1])]
        )
        if len(names) != X_arr.shape[1]:
            raise InvalidInputError(
                "feature_names", names, f"{X_arr.shape[1]} names (one per column of X)"
            )
        self.feature_names_ = names
        self.X_ = X_arr
        self.results_ = results
        self.meta_ = dict(meta or {})
        self.problem_ = problem
        self.bounds_ = bounds
        # scikit-learn's KDTree queried directly: NearestNeighbors.kneighbors validates
        # its input on every call (measured: median 0.29 ms a query against 0.06 ms),
        # and brute force pays a thread pool per query (~30 ms)
        self.nn_ = KDTree(X_arr)
        return self

    @classmethod
    def from_store(
        cls, store: ResultStore, *, keys: Sequence[str] | None = None, n_neighbors: int = 1
    ) -> ConfigLookup:
        """Fit on the samples in a sweep's store (only ``keys`` if given)."""
        wanted = None if keys is None else set(keys)
        rows = [s for k, s in store.items() if wanted is None or k in wanted]
        if not rows:
            raise ModelFileError(
                str(store.path), "has no finished samples to fit on (run 'taskcentric toc build')"
            )
        names = sorted(rows[0].params)
        for s in rows:
            if sorted(s.params) != names:
                raise ModelFileError(
                    str(store.path),
                    f"sample {s.key!r} has parameters {sorted(s.params)}, others {names}",
                )
        X = np.array([[s.params[n] for n in names] for s in rows], dtype=float).reshape(
            len(rows), len(names)
        )
        problem = store.problem
        if problem is None or problem.kind != "toc_sweep":
            kind = problem.kind if problem is not None else "an old store"
            raise ModelFileError(str(store.path), f"holds {kind}, not a TOC sweep to fit on")
        return cls(n_neighbors=n_neighbors).fit(
            X, [s.result for s in rows], feature_names=names, meta=describe(problem),
            problem=problem, bounds=sweep_bounds(problem),
        )

    # ------------------------------------------------------------------ predict
    def _check_fitted(self) -> None:
        if not hasattr(self, "nn_"):
            raise NotFittedError(
                "This ConfigLookup is not fitted yet; call fit(X, y), from_store() or load()."
            )

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "nn_")

    def _as_queries(self, X: ArrayLike) -> NDArray[np.float64]:
        Q = np.asarray(X, dtype=float)
        if Q.ndim == 1:
            Q = Q[None]
        d = len(self.feature_names_)
        if Q.ndim != 2 or Q.shape[1] != d:
            raise InvalidInputError(
                "X", f"shape {np.shape(X)}", f"(n_queries, {d}) values of {self.feature_names_}"
            )
        if not np.all(np.isfinite(Q)):
            raise InvalidInputError("X", "non-finite values", "finite uncontrollable values")
        return Q

    def kneighbors(self, X: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Distances ``(n_queries, n_neighbors)`` [m/rad] and sample indices of the nearest."""
        self._check_fitted()
        return self.nn_.query(self._as_queries(X), k=int(self.n_neighbors))

    def predict_index(self, X: ArrayLike) -> NDArray[np.intp]:
        """Index into ``results_`` of the chosen sample per query row, ``(n_queries,)``."""
        _, idx = self.kneighbors(X)
        if idx.shape[1] == 1:
            return idx[:, 0]
        scores = np.array([float(r.get("score", -math.inf)) for r in self.results_])
        # best score among the neighbours; ties go to the nearer sample (argmax takes the first)
        return idx[np.arange(idx.shape[0]), np.argmax(scores[idx], axis=1)]

    def predict(self, X: ArrayLike) -> list[dict[str, Any]]:
        """The result dict chosen for each query row of ``X`` ``(n_queries, n_features)``."""
        return [self.results_[i] for i in self.predict_index(X)]

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path, *, key: bytes | None = None) -> None:
        """Write the lookup as JSON with its checksum (atomically: a crash leaves the old
        file): a SHA-256, or with ``key`` (a cache's: :mod:`taskcentric.cache_key`) an
        HMAC-SHA256 that only :meth:`load` with the same key accepts."""
        from taskcentric.fileio import atomic_write_text

        self._check_fitted()
        doc = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "version": __version__,
            "n_neighbors": int(self.n_neighbors),
            "feature_names": list(self.feature_names_),
            "meta": self.meta_,
            "problem": None if self.problem_ is None else self.problem_.to_json(),
            "bounds": None if self.bounds_ is None else
            {k: [lo, hi] for k, (lo, hi) in self.bounds_.items()},
            "X": self.X_.tolist(),
            "results": self.results_,
        }
        doc = json.loads(json.dumps(doc))  # the checksum is of what load will read
        doc["checksum"] = _checksum(doc, key)
        atomic_write_text(path, json.dumps(doc))

    @classmethod
    def load(cls, path: str | Path, *, check_inputs: bool = True, problem: Problem | None = None,
             key: bytes | None = None) -> ConfigLookup:
        """Read a file written by :meth:`save`, check it and rebuild the index.

        Args:
            path: the lookup file.
            check_inputs: compare the recorded task, room, person and robot with how
                they read now (an input whose file is gone is not compared), and the
                taskcentric version with this one.
            problem: the problem the caller asks for; the lookup must record exactly
                this one (its digest), whatever it was called or where it was found.
                Given, it replaces ``check_inputs`` (it was made from the inputs now).
            key: the cache key the file was saved with; without it, only a plain
                SHA-256 checksum (a shared file) is accepted.

        Refused (``ModelFileError``, or ``ProblemMismatchError`` saying what differs):
        not a regular file, not a lookup, an older format, a checksum that does not
        match or is not of the kind asked for, configurations non-finite or outside
        the recorded bounds, another problem than ``problem``, and, with
        ``check_inputs``, inputs or a version that differ now.
        """
        p = Path(path)
        if not p.exists():  # anything else (a FIFO, a folder) is refused by read_json
            raise ModelFileError(
                str(p), "no such lookup file (write one with 'taskcentric toc build')"
            )
        from taskcentric.fileio import read_json
        from taskcentric.schemas.common import validate
        from taskcentric.schemas.lookup import LookupFile

        doc = read_json(p, kind="lookup file", max_bytes=64 * 1024 * 1024)
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
            raise ModelFileError(str(p), f"format is {got!r}, expected {FORMAT!r}")
        if doc.get("format_version") != FORMAT_VERSION:
            raise ModelFileError(
                str(p),
                f"format_version {doc.get('format_version')!r} (written by taskcentric "
                f"{doc.get('version', '?')}); this taskcentric {__version__} reads "
                f"{FORMAT_VERSION}; {REBUILD_OTHER}",
            )
        _check_checksum(doc, key, str(p))
        validate(LookupFile, doc, str(p))  # the fields' types, finite numbers
        try:
            X = np.array(doc["X"], dtype=float).reshape(len(doc["X"]), len(doc["feature_names"]))
        except (TypeError, ValueError):
            raise ModelFileError(
                str(p), f"field 'X' is not a list of {len(doc['feature_names'])}-number rows"
            ) from None
        wanted, problem, bounds = problem, None, None
        if doc.get("problem") is None and wanted is not None:
            raise ModelFileError(str(p), "records no problem, so it cannot show it was built "
                                         f"for this one ({wanted.kind}); {REBUILD}")
        if doc.get("problem") is not None:
            try:
                problem = Problem.from_json(doc["problem"])
            except (TypeError, ValueError, OverflowError) as e:
                raise ModelFileError(str(p), f"field 'problem': {e}; {REBUILD}") from None
            if wanted is not None and problem.digest != wanted.digest:
                raise ProblemMismatchError(str(p), differences(problem, wanted), "this lookup",
                                           REBUILD_OTHER)
            room = problem.contents.get("room") if isinstance(problem.contents, dict) else None
            params = room.get("parameters") if isinstance(room, dict) else None
            if isinstance(params, dict):  # the features are the room's uncontrollable DoFs
                sampled = sorted(k for k, v in params.items()
                                 if isinstance(v, dict) and v.get("role") == "uncontrollable")
                if sorted(doc["feature_names"]) != sampled:
                    raise ModelFileError(str(p), f"field 'feature_names' {doc['feature_names']} "
                                                 f"are not the room's uncontrollable parameters "
                                                 f"{sampled}; {REBUILD}")
            if check_inputs and wanted is None:
                found = differences(problem, current_problem(problem))
                if found:
                    raise ProblemMismatchError(str(p), found, "this lookup", REBUILD_OTHER)
        if doc.get("bounds") is not None:
            b = doc["bounds"]
            ok = isinstance(b, dict) and all(
                isinstance(v, list) and len(v) == 2
                and all(isinstance(x, int | float) and math.isfinite(x) for x in v)
                for v in b.values())
            if not ok:
                raise ModelFileError(str(p), "field 'bounds' is not {parameter: [lo, hi]}")
            bounds = {k: (float(v[0]), float(v[1])) for k, v in b.items()}
        try:
            return cls(n_neighbors=doc["n_neighbors"]).fit(
                X, doc["results"], feature_names=doc["feature_names"], meta=doc.get("meta"),
                problem=problem, bounds=bounds,
            )
        except InvalidInputError as e:
            raise ModelFileError(str(p), str(e)) from None


def _checksum(doc: Mapping[str, Any], key: bytes | None = None) -> str:
    body = {k: v for k, v in doc.items() if k != "checksum"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=True)
    if key is not None:
        return "hmac-sha256:" + keyed_digest(key, text)
    return "sha256:" + text_digest(text)


def _check_checksum(doc: Mapping[str, Any], key: bytes | None, source: str) -> None:
    """Refuse a lookup whose checksum is missing, of another kind than ``key`` asks for
    (keyed in a cache, plain in a shared file) or does not match its content."""
    got = doc.get("checksum")
    keyed = isinstance(got, str) and got.startswith("hmac-sha256:")
    if got is None:
        raise ModelFileError(source, f"has no checksum: edited by hand or damaged; {REBUILD}")
    if key is not None and not keyed:
        raise ModelFileError(source, "has a plain checksum, not this installation's cache "
                                     "key's: it was not written into this cache by taskcentric")
    if key is None and keyed:
        raise ModelFileError(source, "is a cache entry signed with its installation's key, "
                                     "which cannot be checked here; write a lookup to share "
                                     "with 'taskcentric toc build --out'")
    want = _checksum(doc, key)
    if not isinstance(got, str) or not hmac.compare_digest(got.encode(), want.encode()):
        raise ModelFileError(source, f"does not match its checksum: edited by hand or "
                                     f"damaged; {REBUILD}")


def describe(problem: Problem) -> dict[str, str]:
    """What a sweep was for, in words: its labels (names or paths) and settings."""
    settings = {k: v for k, v in problem.components.items() if k not in problem.contents}
    return {**problem.labels, **settings}


def sweep_bounds(problem: Problem) -> dict[str, tuple[float, float]]:
    """The configuration bounds [m, rad] of a sweep's room and robot (as they read now)."""
    from taskcentric.models.scene import Scene
    from taskcentric.toc.result import config_bounds

    labels = problem.labels
    try:
        scene = Scene(labels["env"], labels.get("person", "male_50th"),
                      labels.get("robot", "pr2"))
    except KeyError as e:
        raise TaskcentricError(f"the sweep's problem names no {e.args[0]}") from None
    return config_bounds(scene)
