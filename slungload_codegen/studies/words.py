"""The words a run is described with (``plant``, ``vehicles``, ``cables``, ``turbulence``, ``backend``)
and the check that they agree with its controller and its sampling (:func:`check_plant`)."""

from __future__ import annotations

from ..errors import ParameterError

__all__ = ["BACKENDS", "PLANTS", "CABLES", "TURBULENCE", "TURBULENCE_INTENSITIES", "VEHICLES", "REJECTION", "DRAG",
           "check_plant"]

BACKENDS = ("c", "numpy")  # the kernel backend a scenario runs on
PLANTS = ("model", "mujoco")  # a scenario's plant: our model (perturbed or not), or the MuJoCo engine
# our model's cables: rods (a slack cable ends the run) or slack-capable (MuJoCo's tendons are slack-capable anyway)
CABLES = ("taut", "hybrid")
TURBULENCE = ("none", "dryden")  # the wind's turbulence (Dryden: slc.Dryden, seeded by the spec's seed)
TURBULENCE_INTENSITIES = ("light", "moderate", "severe")
VEHICLES = ("point", "rigid")  # on MuJoCo: point masses (force controller) or quadrotors (attitude controller)
REJECTION = ("none", "observer", "integral")  # the paper's law, or it with a disturbance estimate cancelled (§12)
DRAG = ("on", "off")  # on: the airframe's drag (always on rigid vehicles, elsewhere where the air moves); off: none


def check_plant(out: dict) -> None:
    """A scenario's plant and vehicles agree with its controller and its sampling."""
    if out["plant"] not in PLANTS:
        raise ParameterError(f"plant must be one of {PLANTS}; got {out['plant']!r}")
    if out.get("backend", "c") not in BACKENDS:  # a sweep's backend is the sweep's argument
        raise ParameterError(f"backend must be one of {BACKENDS}; got {out['backend']!r}")
    if out["vehicles"] not in VEHICLES:
        raise ParameterError(f"vehicles must be one of {VEHICLES}; got {out['vehicles']!r}")
    if out["cables"] not in CABLES:
        raise ParameterError(f"cables must be one of {CABLES}; got {out['cables']!r}")
    if out["turbulence"] not in TURBULENCE:
        raise ParameterError(f"turbulence must be one of {TURBULENCE}; got {out['turbulence']!r}")
    if out["turbulence_intensity"] not in TURBULENCE_INTENSITIES:
        raise ParameterError(f"turbulence_intensity must be one of {TURBULENCE_INTENSITIES}; got "
                             f"{out['turbulence_intensity']!r}")
    if out.get("rejection", "none") not in REJECTION:
        raise ParameterError(f"rejection must be one of {REJECTION}; got {out['rejection']!r}")
    if out.get("drag", "on") not in DRAG:
        raise ParameterError(f"drag must be one of {DRAG}; got {out['drag']!r}")
    wind = [k for k in ("mean_wind_x", "mean_wind_y", "mean_wind_z") if k in out["fixed"] or k in out.get("axes", {})]
    if out.get("drag", "on") == "off" and (wind or out["turbulence"] != "none"):
        raise ParameterError("drag = 'off' with a mean wind or turbulence: without drag the air cannot act on the "
                             "bodies (drop one of them)")
    forces = [k for k in ("wind_x", "wind_y", "wind_z", "load_force_x", "load_force_y", "load_force_z")
              if k in out["fixed"] or k in out.get("axes", {})]
    if any(k.startswith("wind_") for k in forces) and any(k.startswith("load_force_") for k in forces):
        raise ParameterError("give the force on the load as load_force_* (wind_* is its earlier name), not both")
    if out.get("rejection", "none") != "none" and not ("control_rate" in out["fixed"] or "control_rate" in
                                                       out.get("axes", {})):
        raise ParameterError(f"rejection = {out['rejection']!r} steps its disturbance estimate once per sample: it "
                             "runs sampled-data control; give a control rate (--control-rate HZ, or control_rate "
                             "under [fixed])")
    if out["turbulence"] == "none" and out["turbulence_intensity"] != "light":
        raise ParameterError(f"turbulence_intensity = {out['turbulence_intensity']!r} is the Dryden turbulence's: it "
                             "needs turbulence = 'dryden' (--turbulence dryden)")
    if out.get("airframe", "generic") != "generic":
        if not isinstance(out["airframe"], str):
            raise ParameterError(f"airframe must be a name or the path of a .toml file; got {out['airframe']!r}")
        if out["plant"] != "mujoco" or out["vehicles"] != "rigid":
            raise ParameterError(f"airframe = {out['airframe']!r} is a rigid vehicle's body, rotors and motors: it needs "
                                 "plant = 'mujoco' and vehicles = 'rigid' (for its masses alone on our model, set "
                                 "[params] m1, m2)")
        from ..sim.airframes import airframe

        airframe(out["airframe"])  # a named error for an unknown or malformed one
    rate = "control_rate" in out["fixed"] or "control_rate" in out.get("axes", {})
    sensor = [k for k in ("sensor_rate", "sensor_latency") if k in out["fixed"] or k in out.get("axes", {})]
    if sensor and not rate:
        raise ParameterError(f"{' and '.join(sensor)} need sampled-data control: give a control rate "
                             "(--control-rate HZ, or control_rate under [fixed])")
    if "restitution" in out["fixed"] or "restitution" in out.get("axes", {}):
        if out["cables"] != "hybrid" or out["plant"] != "model":
            raise ParameterError("restitution is the hybrid cables' re-tightening rule: it needs cables = 'hybrid' "
                                 "on plant = 'model'")
    if out["plant"] == "model":
        if "engine_step" in out["fixed"] or "engine_step" in out.get("axes", {}):
            raise ParameterError("engine_step is the MuJoCo plant's engine step: it needs plant = 'mujoco' (our "
                                 "model's steps are control_rate and substeps)")
        if out["vehicles"] != "point":
            raise ParameterError("vehicles = 'rigid' (rigid-body quadrotors) needs plant = 'mujoco'")
        if out["cables"] == "hybrid":
            if not rate:
                raise ParameterError("cables = 'hybrid' runs sampled-data control: give a control rate "
                                     "(--control-rate HZ, or control_rate under [fixed])")
            if out["attitude"]:
                raise ParameterError("cables = 'hybrid' flies the force controller (attitude = false)")
        return
    if "control_rate" not in out["fixed"] and "control_rate" not in out.get("axes", {}):
        raise ParameterError("plant = 'mujoco' runs sampled-data control: give a control rate "
                             "(--control-rate HZ, or control_rate under [fixed])")
    rigid = out["vehicles"] == "rigid"
    if rigid != out["attitude"]:
        raise ParameterError("on MuJoCo, rigid-body vehicles fly the attitude controller (attitude = true) and point "
                             f"masses the force controller (attitude = false); got vehicles = {out['vehicles']!r} "
                             f"with attitude = {str(out['attitude']).lower()}")
