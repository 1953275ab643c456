"""`MlpPolicy`: a policy network as a NumPy forward pass, from a policy file or from arrays."""

from __future__ import annotations

import numpy as np

from ._tqw import policy_tensors


def elu(x: np.ndarray) -> np.ndarray:
    """ELU with alpha 1, the networks' activation."""
    return np.where(x > 0.0, x, np.expm1(np.minimum(x, 0.0)))


class MlpPolicy:
    """`actions = W_L elu(... elu(W_1 x + b_1)) + b_L` with `x = (obs - mean) / std` when there is
    a normaliser: the raw outputs, before the controller's clip and scales (what `VecEnv.step`
    takes).

    Its arithmetic is float32 NumPy, so its outputs match the controller's inference to float32
    rounding, not bit for bit (`tqw.Controller` gives the controller's bits).
    """

    def __init__(
        self,
        layers: list[tuple[np.ndarray, np.ndarray]],
        normaliser: tuple[np.ndarray, np.ndarray] | None = None,
        kind: str = "",
    ) -> None:
        self.layers = [
            (np.asarray(w, dtype=np.float32), np.asarray(b, dtype=np.float32)) for w, b in layers
        ]
        self.normaliser = (
            None
            if normaliser is None
            else tuple(np.asarray(a, dtype=np.float32) for a in normaliser)
        )
        self.kind = kind

    @classmethod
    def load(cls, path: str) -> MlpPolicy:
        """The network of the policy file at `path` (checked as the controller checks it)."""
        t = policy_tensors(path)
        return cls(t["layers"], t["normaliser"], t["kind"])

    @property
    def obs_dim(self) -> int:
        """Input size."""
        return self.layers[0][0].shape[1]

    @property
    def action_dim(self) -> int:
        """Output size."""
        return self.layers[-1][0].shape[0]

    def weights(self) -> list[np.ndarray]:
        """Every array, in order (what a learner sends to its actors)."""
        out = [] if self.normaliser is None else list(self.normaliser)
        for w, b in self.layers:
            out += [w, b]
        return out

    def set_weights(self, arrays: list[np.ndarray]) -> None:
        """Replaces every array by `arrays`, in `weights()`'s order and shapes."""
        arrays = list(arrays)
        if self.normaliser is not None:
            self.normaliser = (arrays.pop(0), arrays.pop(0))
        self.layers = [(arrays[2 * i], arrays[2 * i + 1]) for i in range(len(self.layers))]

    def hidden(self, obs: np.ndarray) -> np.ndarray:
        """The last hidden layer's activations, `batch x width`."""
        x = np.asarray(obs, dtype=np.float32)
        if self.normaliser is not None:
            mean, std = self.normaliser
            x = (x - mean) / std
        for w, b in self.layers[:-1]:
            x = elu(x @ w.T + b)
        return x

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Raw actions for `obs` (`batch x obs_dim` or `obs_dim`)."""
        w, b = self.layers[-1]
        return self.hidden(obs) @ w.T + b
