"""Helpers of the simulator tests.

``fitted_tanker()``: the MSS tanker (canonical, at CO) with hydro2vessel's own fluid-memory fit.
``mss_memory_model()`` assembles MSS's own fits (``*ABC.mat``) where a test compares with them.
``supply_from_mss()`` builds a supply-vessel dataset from MSS's files, used where a test needs
MSS's own numbers.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.io

from conftest import sample

TEMPORARY_MEMORY_MODEL = False


def mss_memory_model(path, ndof: int = 6):
    """(A_r, B_r, C_r) assembled from an MSS ``*ABC.mat`` (cells Ar/Br/Cr per coupling)."""
    from hydro2vessel import fitting

    abc = scipy.io.loadmat(path, simplify_cells=True)["vesselABC"]
    blocks = {}
    for i in range(ndof):
        for k in range(ndof):
            A = np.atleast_2d(np.asarray(abc["Ar"][i, k], float))
            if A.size == 0 or not np.any(A):
                continue
            B = np.asarray(abc["Br"][i, k], float).reshape(-1, 1)
            C = np.asarray(abc["Cr"][i, k], float).reshape(1, -1)
            blocks[(i, k)] = (A, B, C)
    return fitting.assemble_mimo(blocks, ndof)


@functools.cache
def fitted_tanker():
    """The MSS tanker (canonical, at CO) with a stored fluid-memory model."""
    import hydro2vessel as h2v
    from hydro2vessel import fitting

    tanker = h2v.read(sample("mss-tanker-wamit", "tanker.out"),
                      particulars=sample("mss-tanker-wamit", "particulars.toml"))
    # the default fit is accepted when the vessel's RAOs follow the data's within 2 % (issue 12);
    # the FDI route needed R2 >= 0.999 for that near the heave and roll resonances
    return fitting.fit(tanker)


@functools.cache
def supply_from_mss():
    """TEMPORARY development stand-in for ``hydro2vessel.read(<supply input.re7>) + fit``: a
    canonical supply-vessel dataset built from MSS's ``supply.mat`` (veres2vessel) and the memory
    model of ``supplyABC.mat`` (vessel2ss).

    MSS's defects are undone (conventions §9.5): headings 190-350 deg are rebuilt by mirroring
    0-180 deg (MSS copies the yaw drift without its sign change), and the force/motion RAOs and
    drift, which MSS leaves at the VERES motion reference point (x = -5.386 m, phase referred
    there too), are moved to CO like the matrices. A_inf is MSS's identified A_inf (vesselABC.MA);
    B_v is MSS's Bv at its lowest frequency (what MSS's DP block uses). Zero speed only.
    """
    import hydro2vessel.dataset as dsm
    from hydro2vessel import fitting, transforms

    mat = scipy.io.loadmat(sample("mss-supply-shipx", "mss-reference", "supply.mat"), simplify_cells=True)["vessel"]
    abc_path = sample("mss-supply-shipx", "mss-reference", "supplyABC.mat")
    abc = scipy.io.loadmat(abc_path, simplify_cells=True)["vesselABC"]
    omega = np.asarray(mat["freqs"], float)
    heading = np.asarray(mat["headings"], float)
    half = heading <= np.pi + 1e-9
    main = mat["main"]
    dofs = dsm.dof_labels()

    def rao(part):  # (omega, heading, dof) complex at speed 0, half circle
        amp = np.stack([part["amp"][i][:, :, 0] for i in range(6)], axis=-1)
        if "phase" not in part:
            return amp[:, half]
        phase = np.stack([part["phase"][i][:, :, 0] for i in range(6)], axis=-1)
        return (amp * np.exp(1j * phase))[:, half]

    veres_point = np.array([-5.386, 0.0, 0.0])  # XMTN = LCG, on the waterline (conventions §8.4)
    waves = dsm.build_dataset(
        omega=omega, wave_direction=heading[half], forward_speed=[0.0], dofs=dofs,
        data={"excitation_force": rao(mat["forceRAO"])[None], "motion_rao": rao(mat["motionRAO"])[None],
              "mean_drift_force": rao(mat["driftfrc"]).real[None], "reference_point": veres_point,
              "phase_reference_point": veres_point, "rho": float(main["rho"]), "g": float(main["g"]),
              "water_depth": np.inf},
        attrs={"hull_symmetry": "xz"})
    waves = transforms.move_reference_point(waves, "co")
    waves = transforms.mirror_headings(waves)
    A = np.transpose(np.asarray(mat["A"], float), (2, 0, 1))[None]
    B = np.transpose(np.asarray(mat["B"], float), (2, 0, 1))[None]
    matrices = dsm.build_dataset(
        omega=omega, wave_direction=waves["wave_direction"].values, forward_speed=[0.0], dofs=dofs,
        data={"inertia_matrix": np.asarray(mat["MRB"], float), "added_mass": A, "radiation_damping": B,
              "hydrostatic_stiffness": np.asarray(mat["C"], float)[:, :, 0],
              "added_mass_infinite_frequency": np.asarray(abc["MA"], float)[None],
              "viscous_damping": np.asarray(mat["Bv"], float)[:, :, 0],
              "Lpp": float(main["Lpp"]), "beam": float(main["B"]), "draught": float(main["T"]),
              "center_of_gravity": np.array([float(main["CG"][0]), 0.0, float(main["T"]) - float(main["CG"][2])])},
        attrs={"source_code": "MSS supply.mat (ShipX VERES 4.02.3 via veres2vessel)", "hull_symmetry": "xz"})
    ds = xr_merge(matrices, waves)
    model = mss_memory_model(abc_path)
    return fitting.store_state_space(ds, [model], "MSS vessel2ss (supplyABC.mat), temporary test model")


def xr_merge(matrices, waves):
    import xarray as xr

    keep = ["excitation_force", "motion_rao", "mean_drift_force", "reference_point", "phase_reference_point",
            "rho", "g", "water_depth"]
    out = xr.merge([matrices, waves[keep]], combine_attrs="override")
    out.attrs.update({k: v for k, v in waves.attrs.items() if k in ("history", "reference_point_name")})
    return out


def steady_response(ds, omega, beta, decay, settle: float = 8.0, time_step: float = 0.05):
    """Amplitude and phase of heave, roll, pitch after ``settle`` decay times of the transient."""
    from hydro2vessel.simulation import simulate
    from hydro2vessel.simulation.verification import harmonic_fit

    T = 2 * np.pi / omega
    duration = 5 * T + settle / decay + 20 * T
    sc = {"waves": {"spectrum": "regular", "omega": omega, "amplitude": 1.0, "direction": beta, "drift": "none"},
          "simulation": {"duration": duration, "time_step": time_step, "output_interval": time_step}}
    run = simulate(sc, vessel=ds)
    t = run["time"].values
    n_periods = 10
    keep = t >= t[-1] - n_periods * T - 1e-9
    dofs = {"Heave": 2, "Roll": 3, "Pitch": 4}
    return {name: harmonic_fit(t[keep], run["eta"].values[keep, i], omega) for name, i in dofs.items()}, run
