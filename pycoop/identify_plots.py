"""The identification's validation figure: projected torques predicted against measured on a held-out
part of a log, one panel per equation (``pycoop.chain_fit.validate_chain``'s arrays)."""
import numpy as np

__all__ = ["validation"]


def validation(t, predicted, measured, path=None, title="Held-out log"):
    """A figure of ``measured`` and ``predicted`` (k, n, N m) against ``t`` (k, s), one panel per
    equation with its residual RMS; written as PNG to ``path`` if given. Returns the figure."""
    import matplotlib.pyplot as plt
    t, predicted, measured = (np.asarray(v, dtype=float) for v in (t, predicted, measured))
    if predicted.shape != measured.shape or predicted.ndim != 2 or len(t) != len(measured):
        raise ValueError(f"t, predicted, measured: expected (k,), (k, n), (k, n), got {t.shape}, {predicted.shape}, "
                         f"{measured.shape}")
    n = measured.shape[1]
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(8, 1.6 * n + 1), squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        rms = np.sqrt(np.mean((predicted[:, j] - measured[:, j]) ** 2))
        ax.plot(t, measured[:, j], color="0.4", lw=1.5, label="measured")
        ax.plot(t, predicted[:, j], color="C1", lw=0.8, ls="--", label="predicted")
        ax.set_ylabel(f"(Tᵀτ)$_{j + 1}$ (N m)", fontsize=8)
        ax.text(0.99, 0.95, f"residual RMS {rms:.3g}", transform=ax.transAxes, ha="right", va="top", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_title(f"{title}: projected torques, predicted vs measured")
    axes[0, 0].legend(loc="upper left", fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    if path is not None:
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
    return fig
