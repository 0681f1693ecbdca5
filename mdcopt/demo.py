"""``mdcopt demo``: the main job on the bundled example.

Prints the instance's figures, solves it with every registered method, prints one
comparison table with each method's gap to the exact solver's proven bound, and writes
the route maps, the exact solve's trace and the result documents to a folder.
"""

from __future__ import annotations

from pathlib import Path

from mdcopt import io
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.instance import Instance
from mdcopt.registry import METHODS, solve
from mdcopt.tables import format_comparison, format_instance

DEMO_SEED = 7
DEMO_CONFIG = ScenarioConfig(tasks=12, uavs=3)
"""The bundled example ``examples/demo.json`` is exactly ``generate(DEMO_SEED, DEMO_CONFIG,
"demo")`` (a test checks the bytes)."""

BUNDLED = Path(__file__).resolve().parent.parent / "examples" / "demo.json"


def demo_instance() -> Instance:
    """The bundled example; regenerated from its seed where the file is not at hand
    (an installed wheel has no ``examples/``)."""
    if BUNDLED.exists():
        return io.read_instance(BUNDLED)
    return generate(DEMO_SEED, DEMO_CONFIG, "demo")


def run_demo(instance_path: str | None, out: Path) -> int:
    """Run the demo; returns the exit status."""
    import matplotlib.pyplot as plt

    from mdcopt.plotting import plot_routes, plot_trace

    instance = io.read_instance(instance_path) if instance_path else demo_instance()
    print(format_instance(instance))
    print()
    options: dict[str, dict[str, float]] = {"ortools": {"time_limit_s": 2.0},
                                            "pyvrp": {"time_limit_s": 2.0},
                                            "exact": {"time_limit_s": 60.0}}
    results = [solve(instance, name, "avg", **options.get(name, {})) for name in METHODS]
    exact = next(r for r in results if r.method == "exact")
    print(format_comparison(results, bound_s=exact.bound_s))
    if exact.status == "optimal":
        print(f"\nexact: proven optimal, average completion {exact.objective_s:.3f} s")
    else:
        print(f"\nexact: {exact.status}; bound {exact.bound_s} s ({exact.message})")
    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, len(results), figsize=(5.2 * len(results), 5.4), squeeze=False)
    for ax, result in zip(axes[0], results, strict=True):
        plot_routes(instance, result, ax=ax)
        io.write_json(out / f"{result.method}.json", result.to_dict())
    fig.tight_layout()
    fig.savefig(out / "routes.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    plot_trace(exact, ax=ax)
    fig.tight_layout()
    fig.savefig(out / "exact_trace.png", dpi=120)
    plt.close(fig)
    print(f"\nroute map: {out / 'routes.png'}; the exact solve's incumbent and bound over "
          f"time: {out / 'exact_trace.png'}; result documents: {out}/<method>.json")
    return 0
