"""Figures of the simulated demos (matplotlib, Agg backend)."""
from __future__ import annotations

import numpy as np


def _plot_obstacle(result, cfg, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.patches as mpatches
    import matplotlib.pyplot as plt
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.2))
    _box_outline(ax, cfg)
    (hx, hy, hz), (cx, cy, _) = result["obstacle"]["half_extents"], result["obstacle"]["center"]
    ax.add_patch(mpatches.Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color="tab:blue",
                                    alpha=0.6, label="obstacle"))
    ax2.add_patch(mpatches.Rectangle((cy - hy, 0), 2 * hy, 2 * hz, color="tab:blue", alpha=0.6,
                                     label="obstacle"))
    cmap = plt.get_cmap("viridis")
    its = result["iterations"]
    for d in result["demonstrations"]:
        d = np.asarray(d)
        ax.plot(d[:, 0], d[:, 1], color="0.8", lw=0.8, zorder=0)
        ax2.plot(d[:, 1], d[:, 2] - 0.011, color="0.8", lw=0.8, zorder=0)
    for k, it in enumerate(its):
        p = np.asarray(it["path"])
        col = cmap(k / max(len(its) - 1, 1))
        lab = f"it {it['iteration']}: {'ok' if it['success'] else 'hit'}"
        ax.plot(p[:, 0], p[:, 1], color=col, label=lab)
        ax2.plot(p[:, 1], p[:, 2] - 0.011, color=col, label=lab)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("reach plans (top view; grey: demonstrations)")
    ax.legend(fontsize=7)
    ax2.set_xlabel("y (m)")
    ax2.set_ylabel("fingertip height (m)")
    ax2.set_title("side view")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _box_outline(ax, cfg):
    from .._scene import _box_parts
    import matplotlib.patches as mpatches
    for (hx, hy, _), (cx, cy, _) in _box_parts(cfg):
        ax.add_patch(mpatches.Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color="0.6"))


def _plot_grasp(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .._scene import SceneConfig
    cfg = SceneConfig()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.2))
    _box_outline(ax, cfg)
    its = result["transfer"]["iterations"]
    cmap = plt.get_cmap("viridis")
    for k, it in enumerate(its):
        p = np.asarray(it["path"])
        col = cmap(k / max(len(its) - 1, 1))
        lab = f"it {it['iteration']}: {'ok' if it['success'] else 'hit'}"
        ax.plot(p[:, 0], p[:, 1], color=col, label=lab)
        s = np.linalg.norm(p[:, :2] - p[0, :2], axis=1)
        ax2.plot(s, p[:, 2] - cfg.grasp_height, color=col, label=lab)
        if it["first_contact"] is not None:
            fc = it["first_contact"]
            ax.plot(fc[0], fc[1], "rx")
    for it in result.get("baseline_lambda0", {}).get("iterations", [])[:1]:
        p = np.asarray(it["path"])
        ax.plot(p[:, 0], p[:, 1], "k--", lw=1, label="lambda=0")
        ax2.plot(np.linalg.norm(p[:, :2] - p[0, :2], axis=1), p[:, 2] - cfg.grasp_height,
                 "k--", lw=1, label="lambda=0")
    for _, p in [(None, np.asarray(d)) for d in result["demonstrations"]["transfer"]]:
        ax2.plot(np.linalg.norm(p[:, :2] - p[0, :2], axis=1), p[:, 2] - cfg.grasp_height,
                 color="0.8", lw=0.8, zorder=0)
    ax2.axhline(cfg.wall_height, color="0.5", ls=":", label="wall top")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("transfer plans over the grid box (top view)")
    ax.legend(fontsize=7)
    ax2.set_xlabel("horizontal distance from the grasp point (m)")
    ax2.set_ylabel("carried bottle's bottom height (m)")
    ax2.set_title("side view (grey: expert demonstrations)")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
