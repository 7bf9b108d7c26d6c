"""The plain-language sentences of the analysis pages and the landing page,
each computed from the tables handed in (no hard-coded results). A table with
a ``scene`` column gets one clause per scene, naming it.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import pandas as pd

from .analysis import (ACCURATE, _numeric, _sort_values, pareto_front, percent,
                       recommendation, scene_groups, usable)
from .formatting import significant


def _scene_lead(scene: str, text: str) -> str:
    """``text`` (a sentence) led by the scene it is about, if there is one."""
    return f"For the {scene} scene, {text[0].lower()}{text[1:]}" if scene else text


def tradeoff_sentence(cases: pd.DataFrame, error: str = "error_l2_final") -> str:
    """Plain-language conclusion of the speed/accuracy studies from their
    numbers: one sentence per scene, naming it."""
    groups = scene_groups(cases)
    return " ".join(_scene_lead(scene, _tradeoff_sentence(part, error))
                    for scene, part in groups)


def _tradeoff_sentence(cases: pd.DataFrame, error: str) -> str:
    table = usable(cases, error)
    if not len(table):
        return "No case of the trade-off study completed, so there is no trade-off to report."
    front = table[pareto_front(table, error=error)]
    kernels = front["kernel"].value_counts()
    best = table.loc[_numeric(table[error]).idxmin()]
    rec = recommendation(cases, targets=(0.01,), error=error).iloc[0]
    text = (f"The Pareto front (no case both cheaper and more accurate) holds {len(front)} of "
            f"{len(table)} completed cases, {kernels.iloc[0]} of them with the "
            f"{kernels.index[0]} kernel; the most accurate case, {best['kernel']} at "
            f"{int(best['particles_across'])} particles across, reaches "
            f"{percent(float(best[error]))} in {significant(best['wall_seconds'], 2)} s")
    if rec["reached"]:
        text += (f", while 1 % is reached most cheaply by {rec['setting']} in "
                 f"{significant(rec['cost'], 2)} s.")
    else:
        text += ", and no case reaches 1 %."
    return text


def orders_sentence(orders: pd.DataFrame) -> str:
    """The range of the observed orders of convergence, per scene."""
    if not len(orders):
        return "No kernel had two completed resolutions to fit an order of convergence."
    texts = []
    for scene, part in scene_groups(orders):
        lo, hi = part.loc[part["order"].idxmin()], part.loc[part["order"].idxmax()]
        texts.append(_scene_lead(scene, (
            f"The observed orders of convergence (least-squares slopes) range from "
            f"{lo['order']:.2f} ({lo['kernel']}) to {hi['order']:.2f} ({hi['kernel']}).")))
    return " ".join(texts)


def stability_sentence(table: pd.DataFrame) -> str:
    """Plain-language summary of the stability map from its numbers."""
    if not len(table):
        return "The stability study has no cases."
    counts = table["class"].value_counts()
    clumped = (f", {counts['clumped']} clumped (completed with two particles nearer than "
               f"the clumping spacing)" if counts.get("clumped", 0) else "")
    parts = [f"Of {len(table)} runs, {counts.get('accurate', 0)} are accurate (< "
             f"{percent(ACCURATE, 2)}), {counts.get('inaccurate', 0)} inaccurate{clumped} and "
             f"{counts.get('diverged', 0)} diverged"]
    several = "scene" in table and table["scene"].nunique() > 1
    for label, lead in (("diverged", "divergence"), ("clumped", "clumping")):
        part = table[table["class"] == label]
        if not len(part):
            continue
        by_axis = part.groupby(["scene", "axis"] if several else "axis")["value_text"].apply(
            lambda v: ", ".join(_sort_values(v)))
        parts.append(f"; {lead} comes from " + "; ".join(
            (f"{key[1]} = {values} ({key[0]})" if several else f"{key} = {values}")
            for key, values in by_axis.items()))
    scenes = sorted(set(table["scene"]) - {""}) if "scene" in table else []
    if scenes:
        parts.insert(0, f"Scene{'s' if len(scenes) > 1 else ''} {', '.join(scenes)}: ")
    return "".join(parts) + "."


def lean_sentence(lengths: pd.DataFrame, snapshots: Mapping[str, float] | None = None) -> str:
    if not len(lengths):
        return "The lean study has no segment-length pairs."
    diff = float(lengths["error_relative_difference"].max())
    cost = float(np.median(lengths["cost_ratio"]))
    particles = float(np.median(lengths["particle_ratio"]))
    finest = lengths.loc[_numeric(lengths["particle_ratio"]).idxmax()]
    text = (f"The shortest periodic segment reproduces the 3-diameter segment's error to within "
            f"{percent(diff)} (relative) while running {significant(cost, 2)} times faster "
            f"(median; it has {significant(particles, 2)} times fewer particles; "
            f"{significant(finest['cost_ratio'], 2)} times for {significant(finest['particle_ratio'], 2)} "
            f"times fewer at the finest resolution, where the fixed cost of a step matters least)")
    if snapshots:
        text += (f", and keeping particle snapshots at 2 of {snapshots['outputs']} output times "
                 f"makes a case file {significant(snapshots['saving_factor'], 2)} times smaller")
    return text + "."


def scale_sentence(effect: pd.DataFrame) -> str:
    if not len(effect):
        return "The fixed-h comparison has no diameter pairs."
    med = effect.groupby("smoothing")["ratio"].median()
    fixed, prop = med.get("fixed h", math.nan), med.get("h proportional to dx", math.nan)
    lost = effect[(effect["status_small_d"] != "completed") | (effect["status_large_d"] != "completed")]
    verdict = ("so the thesis's larger errors at the smaller diameter come from holding h fixed"
               if fixed > 1.2 and abs(prop - 1) < abs(fixed - 1) else
               "so holding h fixed does not explain a scale effect on its own")
    text = (f"Error at D = 1 mm over error at D = 2 mm (median over kernels and particle counts): "
            f"{significant(fixed, missing='n/a')} with the thesis's fixed h, "
            f"{significant(prop, missing='n/a')} with h proportional to the "
            f"spacing, {verdict}")
    if len(lost):
        text += ("; " + ", ".join(f"{r.kernel} {r.particles} ({r.smoothing})" for r in lost.itertuples())
                 + f" diverged at one diameter and {'is' if len(lost) == 1 else 'are'} left out of the median")
    return text + "."
