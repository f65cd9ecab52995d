# %% [markdown]
# # A tour of the Python API
#
# Cells for VS Code, Jupytext or Spyder (`# %%`); run as a script it prints the same.
# `docs/api.md` explains each call. Plan the Mars array, follow its tour with the refill,
# deploy the Apollo line while an observer of one's own keeps the simulated time of every
# template, then draw the map.

# %%
from collections import defaultdict
from pathlib import Path

import action_templates as at

registry = at.load_registry()
mars = at.plan_network(at.load_layout(at.WORLDS_DIR / "mars_jezero_array.yaml"), registry)
print(f"{mars.layout.name}: rack of {mars.layout.rack_capacity}, {len(mars.steps)} steps")
for number, leg in enumerate(mars.legs, start=1):
    refill = "  (back to refill the rack)" if leg.end == "lander" else ""
    print(f"leg {number}: {leg.start} -> {leg.end}, {leg.length_m:.1f} m{refill}")

# %% [markdown]
# An observer is any callable taking one event. This one adds up how long (simulated
# seconds) each template's steps took, from `StepStarted` to `StepFinished`.


# %%
class TemplateClock:
    """Simulated seconds per template, from the events of a run."""

    def __init__(self) -> None:
        self.seconds: defaultdict[str, float] = defaultdict(float)
        self.started: dict[int, tuple[str, float]] = {}

    def __call__(self, event) -> None:
        if isinstance(event, at.StepStarted):
            self.started[event.index] = (event.template, event.time_s)
        elif isinstance(event, at.StepFinished) and event.index in self.started:
            template, began = self.started.pop(event.index)
            self.seconds[template] += event.time_s - began


clock = TemplateClock()
apollo = at.plan_network(at.load_layout(at.WORLDS_DIR / "apollo14_ase.yaml"), registry)
run = at.deploy_network(apollo, registry, observers=[clock])
for name, station in run.stations.items():
    print(f"{name}: ok {station.ok}, tilt {station.tilt_deg:.2f}°, moved {station.moved_m:.2f} m")
for template, seconds in sorted(clock.seconds.items(), key=lambda item: -item[1]):
    print(f"{template:<24} {seconds:7.1f} s simulated")

# %% [markdown]
# The map is a Matplotlib Figure: a notebook shows it when `figure` is a cell's last line.

# %%
figure = at.plot_network_map(run)
out = Path("out/api-tour")
print("wrote", at.save_figure(figure, out / "apollo14_map.png"))
