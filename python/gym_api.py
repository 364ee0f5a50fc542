# Gymnasium's API on metarl's Env and VecEnv, without depending on gymnasium (Debian does not
# ship it): spaces with n / shape / low / high / dtype / sample() / contains() / seed(),
# reset(seed=None, options=None), close(), metadata, render_mode, np_random, unwrapped.
# Run inside the extension module when it is imported (module.cpp), so `Env`, `VecEnv` and
# `Error` below are the module's own. docs/python.md documents it.
import numpy as _np


class Space:
    """The set of a task's actions or observations, as Gymnasium's spaces describe them."""

    def __init__(self, shape, dtype, seed=None):
        self.shape = tuple(shape)
        self.dtype = _np.dtype(dtype)
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def np_random(self):
        """The generator sample() draws from (seeded by seed(); fresh entropy if never seeded)."""
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None):
        self._np_random = _np.random.default_rng(seed)
        return [seed]

    def __contains__(self, x):
        return self.contains(x)


class Discrete(Space):
    """{start, ..., start + n - 1}."""

    def __init__(self, n, start=0, seed=None):
        if int(n) < 1:
            raise Error(f"Discrete: n must be at least 1, got {n}")
        self.n, self.start = int(n), int(start)
        super().__init__((), _np.int64, seed)

    def sample(self, mask=None):
        if mask is not None:
            allowed = _np.flatnonzero(_np.asarray(mask, dtype=_np.int8))
            if allowed.size == 0:
                return self.start
            return int(self.start + self.np_random.choice(allowed))
        return int(self.start + self.np_random.integers(self.n))

    def contains(self, x):
        if isinstance(x, (bool, _np.bool_)):
            return False
        if isinstance(x, (int, _np.integer)):
            v = int(x)
        elif isinstance(x, _np.ndarray) and x.shape == () and _np.issubdtype(x.dtype, _np.integer):
            v = int(x)
        else:
            return False
        return self.start <= v < self.start + self.n

    def __repr__(self):
        return f"Discrete({self.n})" if self.start == 0 else f"Discrete({self.n}, start={self.start})"

    def __eq__(self, other):
        return isinstance(other, Discrete) and (self.n, self.start) == (other.n, other.start)


class MultiDiscrete(Space):
    """A vector of discrete choices, each in [0, nvec[i]): a vector env's batched action."""

    def __init__(self, nvec, seed=None):
        self.nvec = _np.asarray(nvec, dtype=_np.int64)
        super().__init__(self.nvec.shape, _np.int64, seed)

    def sample(self):
        return (self.np_random.random(self.nvec.shape) * self.nvec).astype(self.dtype)

    def contains(self, x):
        x = _np.asarray(x) if isinstance(x, (list, tuple)) else x
        return (isinstance(x, _np.ndarray) and x.shape == self.shape and _np.issubdtype(x.dtype, _np.integer)
                and bool(_np.all((x >= 0) & (x < self.nvec))))

    def __repr__(self):
        return f"MultiDiscrete({self.nvec.tolist()})"

    def __eq__(self, other):
        return isinstance(other, MultiDiscrete) and _np.array_equal(self.nvec, other.nvec)


class Box(Space):
    """Real vectors between low and high (either may be infinite) of one shape."""

    def __init__(self, low, high, shape=None, dtype=_np.float32, seed=None):
        dtype = _np.dtype(dtype)
        if shape is None:
            shape = _np.broadcast(_np.asarray(low), _np.asarray(high)).shape
        self.low = _np.broadcast_to(_np.asarray(low, dtype=dtype), shape).copy()
        self.high = _np.broadcast_to(_np.asarray(high, dtype=dtype), shape).copy()
        if _np.any(self.low > self.high):
            raise Error(f"Box: low {self.low} above high {self.high}")
        super().__init__(shape, dtype, seed)

    def is_bounded(self, manner="both"):
        below, above = bool(_np.all(_np.isfinite(self.low))), bool(_np.all(_np.isfinite(self.high)))
        return {"both": below and above, "below": below, "above": above}[manner]

    def sample(self):
        """Uniform where both bounds are finite, exponential beyond a single one, normal else."""
        low, high = self.low.astype(_np.float64), self.high.astype(_np.float64)
        out = self.np_random.normal(size=self.shape)
        lo_only, hi_only = _np.isfinite(low) & ~_np.isfinite(high), ~_np.isfinite(low) & _np.isfinite(high)
        both = _np.isfinite(low) & _np.isfinite(high)
        out[lo_only] = low[lo_only] + self.np_random.exponential(size=lo_only.sum())
        out[hi_only] = high[hi_only] - self.np_random.exponential(size=hi_only.sum())
        out[both] = self.np_random.uniform(low[both], high[both])
        return _np.clip(out, low, high).astype(self.dtype)

    def contains(self, x):
        if not isinstance(x, _np.ndarray):
            try:
                x = _np.asarray(x, dtype=self.dtype)
            except (ValueError, TypeError):
                return False
        return bool(x.shape == self.shape and _np.can_cast(x.dtype, self.dtype, "same_kind")
                    and _np.all(_np.isfinite(x) | ~_np.isfinite(self.low) | ~_np.isfinite(self.high))
                    and _np.all(x >= self.low) and _np.all(x <= self.high))

    def __repr__(self):
        def bound(b):
            return b.flat[0] if b.size and bool(_np.all(b == b.flat[0])) else b.tolist()
        return f"Box({bound(self.low)}, {bound(self.high)}, {self.shape}, {self.dtype})"

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                and _np.array_equal(self.low, other.low) and _np.array_equal(self.high, other.high))


def _single_spaces(spec):
    """(action space, observation space) of one env of a task, from its spec dict."""
    a = spec["action"]
    if a["discrete"]:
        action = Discrete(a["n"])
    else:
        action = Box(_np.asarray(a["low"], _np.float32), _np.asarray(a["high"], _np.float32), dtype=_np.float32)
    obs = Box(_np.asarray(spec["obs_low"], _np.float32), _np.asarray(spec["obs_high"], _np.float32),
              shape=(spec["obs_dim"],), dtype=_np.float32)
    return action, obs


def _check_options(options):
    if options is not None and not isinstance(options, dict):
        raise TypeError(f"reset: options must be a dict or None, got {type(options).__name__}")


_METADATA = {"render_modes": [], "render_fps": None, "autoreset_mode": None}


def _env_reset(self, seed=None, options=None):
    """-> (obs, info). A seed starts a new stream (and np_random); None continues it, fresh
    entropy the first time. options: a dict (none is read), or None."""
    _check_options(options)
    if seed is not None or self._np_random_ is None:
        self._np_random_ = _np.random.default_rng(seed)
    return self._reset(seed)


def _env_np_random(self):
    if self._np_random_ is None:
        self._np_random_ = _np.random.default_rng()
    return self._np_random_


def _spaces_of(self):
    if self._spaces_ is None:
        self._spaces_ = _single_spaces(self.spec)
    return self._spaces_


for _cls in (Env, VecEnv):  # noqa: F821 (the module's classes)
    _cls.metadata = _METADATA
    _cls.render_mode = None
    _cls._np_random_ = None
    _cls._spaces_ = None
    _cls.reset = _env_reset
    _cls.np_random = property(_env_np_random)
    _cls.close = lambda self: None  # nothing to release: memory only; safe to call again
    _cls.render = lambda self: None
    _cls.unwrapped = property(lambda self: self)
    _cls.__enter__ = lambda self: self
    _cls.__exit__ = lambda self, *exc: self.close()

Env.action_space = property(lambda self: _spaces_of(self)[0])  # noqa: F821
Env.observation_space = property(lambda self: _spaces_of(self)[1])  # noqa: F821

VecEnv.single_action_space = property(lambda self: _spaces_of(self)[0])  # noqa: F821
VecEnv.single_observation_space = property(lambda self: _spaces_of(self)[1])  # noqa: F821


def _batched(space, n):
    if isinstance(space, Discrete):
        return MultiDiscrete(_np.full(n, space.n))
    return Box(_np.broadcast_to(space.low, (n,) + space.shape), _np.broadcast_to(space.high, (n,) + space.shape),
               dtype=space.dtype)


VecEnv.action_space = property(lambda self: _batched(self.single_action_space, self.num_envs))  # noqa: F821
VecEnv.observation_space = property(lambda self: _batched(self.single_observation_space, self.num_envs))  # noqa: F821
VecEnv.metadata = property(  # noqa: F821
    lambda self: dict(_METADATA, autoreset_mode="next_step" if self.autoreset else None))
del _cls
