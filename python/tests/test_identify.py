"""magmas.identify and magmas.spectrum (python/src/bind_identification.cpp) against the C++
library's numbers (`magmas identify --json`), on the shipped tap-test records
(experiments/data/) and on synthetic records of another beam made here in numpy from the
analytic frequencies of a cantilever with a tip mass; recovery of a known EI/rhoA; bad input.
"""
import numpy as np
import pytest

import magmas

from conftest import REPO

DATA = REPO / "experiments" / "data"
SHIPPED = [(str(DATA / "tap_tip0.5kg.csv"), 0.5), (str(DATA / "tap_tip1kg.csv"), 1.0)]
SCALARS = ["EI", "EI_sigma", "rhoA", "rhoA_sigma", "correlation", "ratio_EI_over_rhoA", "ratio_sigma", "chi2",
           "covariance_scale", "beam_mass_residual", "static_tip_residual"]


def load_csv(path):
    """(N, 1 + C) [t, signals...] of a record file (the layout identify takes without sample_rate)."""
    return np.loadtxt(path, delimiter=",", comments="#", skiprows=1 + sum(
        1 for line in open(path) if line.startswith("#")))


def cantilever_tip_mass_hz(EI, rhoA, L, tip_mass, modes):
    """(modes,) natural frequencies, Hz, of a clamped-free Euler-Bernoulli beam (EI N m^2, rhoA kg/m,
    L m) with a point mass (kg, no rotary inertia) at the tip: the roots b = beta L of
    1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0, mu = tip_mass / (rhoA L)
    (divided by cosh b here: no overflow), omega = (b / L)^2 sqrt(EI / rhoA). Independent of the
    library: bracketing on a grid, then bisection to machine precision."""
    mu = tip_mass / (rhoA * L)

    def F(b):
        return 1.0 / np.cosh(b) + np.cos(b) + mu * b * (np.cos(b) * np.tanh(b) - np.sin(b))

    grid = np.linspace(1e-3, 40.0, 40001)
    v = F(grid)
    roots = []
    for i in np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0][:modes]:
        lo, hi = grid[i], grid[i + 1]
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if np.sign(F(mid)) == np.sign(F(lo)) else (lo, mid)
        roots.append(0.5 * (lo + hi))
    assert len(roots) == modes
    return (np.array(roots) / L) ** 2 * np.sqrt(EI / rhoA) / (2 * np.pi)


def free_decay(freq_hz, zeta, amplitude, sample_rate, duration, noise, seed):
    """(N,) sum of the modes' damped free oscillations a_i exp(-zeta_i w_i t) sin(w_d,i t + 0.3 i)
    (w_i = 2 pi f_i natural, w_d,i = w_i sqrt(1 - zeta_i^2)) sampled at t = n / sample_rate, plus
    white Gaussian noise of `noise` times the clean signal's RMS (numpy Generator, `seed`)."""
    t = np.arange(int(round(duration * sample_rate))) / sample_rate
    w = 2 * np.pi * np.asarray(freq_hz)
    wd = w * np.sqrt(1 - np.asarray(zeta) ** 2)
    y = sum(a * np.exp(-z * wi * t) * np.sin(wdi * t + 0.3 * i)
            for i, (a, z, wi, wdi) in enumerate(zip(amplitude, zeta, w, wd)))
    rng = np.random.default_rng(seed)
    return t, y + noise * np.sqrt(np.mean(y ** 2)) * rng.standard_normal(t.size)


# Another beam than the shipped records': L = 2 m, EI = 30 N m^2, rhoA = 0.3 kg/m, tip masses 0.4
# and 1.2 kg, damping 1 % and 2 %, 25 s at 200 Hz, 1 % noise.
SYN_L, SYN_EI, SYN_RHOA = 2.0, 30.0, 0.3
SYN_MASSES = [0.4, 1.2]
SYN_ZETA = [0.01, 0.02]


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """The synthetic records as signals (N,), and as CSV files [time, signal] (17 digits: the
    file's numbers are the arrays' exactly) for the CLI."""
    d = tmp_path_factory.mktemp("records")
    signals, paths = [], []
    for i, m in enumerate(SYN_MASSES):
        f = cantilever_tip_mass_hz(SYN_EI, SYN_RHOA, SYN_L, m, 2)
        t, y = free_decay(f, SYN_ZETA, [1.0, 0.3], 200.0, 25.0, 0.01, seed=11 + i)
        p = d / f"syn_{m}kg.csv"
        np.savetxt(p, np.column_stack([t, y]), delimiter=",", fmt="%.17g", header="time,deflection", comments="")
        signals.append(y)
        paths.append(str(p))
    return signals, paths


def assert_same_as_cli(r, c):
    """Every number of the binding's dict equals the CLI's JSON (same C++ code, same input)."""
    assert r["status"] == c["status"]
    assert r["converged"] == c["converged"] and r["identifiable"] == c["identifiable"]
    assert r["explanation"] == c["explanation"]
    assert r["dof"] == c["dof"]
    for k in SCALARS:
        if c[k] is None:
            assert r[k] is None, k
        else:
            assert r[k] == pytest.approx(c[k], rel=1e-12, abs=1e-300), k
    assert len(r["records"]) == len(c["records"])
    for rr, cr in zip(r["records"], c["records"]):
        assert rr["tip_mass"] == cr["tip_mass"]
        for k in ["frequencies_hz", "frequency_sigma_hz", "model_frequencies_hz", "residuals_hz"]:
            np.testing.assert_allclose(rr[k], cr[k], rtol=1e-12, atol=1e-15, err_msg=k)
        if cr["kind"] == "record":
            np.testing.assert_allclose(rr["damping_ratio"], [p["damping_ratio"] for p in cr["peaks"]], rtol=1e-12)
            np.testing.assert_allclose(rr["damping_sigma"], [p["damping_sigma"] for p in cr["peaks"]], rtol=1e-12)
            assert rr["samples"] == cr["samples"]
            assert rr["sample_rate_hz"] == pytest.approx(cr["sample_rate_hz"], rel=1e-12)


def test_shipped_records_as_arrays_match_cli(cli):
    c = cli("identify", "--length", 2.5, "--data", SHIPPED[0][0], "--tip-mass", 0.5,
            "--data", SHIPPED[1][0], "--tip-mass", 1)
    arrays = [load_csv(p) for p, _ in SHIPPED]
    assert arrays[0].shape == (5000, 3)
    r = magmas.identify(arrays, [m for _, m in SHIPPED], 2.5)
    assert_same_as_cli(r, c)
    assert r["status"] == "ok" and r["success"] and r["message"] is None
    assert isinstance(r["records"][0]["frequencies_hz"], np.ndarray)
    # The simulated beam (experiments/data/README.md): EI = 51.3, rhoA = 0.205, within 2 sigma.
    assert abs(r["EI"] - 51.3) < 2 * r["EI_sigma"]
    assert abs(r["rhoA"] - 0.205) < 2 * r["rhoA_sigma"]
    # The same from the file paths (the CLI's reader).
    assert_same_as_cli(magmas.identify([p for p, _ in SHIPPED], [m for _, m in SHIPPED], 2.5), c)


def test_options_match_cli(cli):
    """One record, 3 modes, beam mass, fewer bootstrap replicas: the options reach the C++."""
    path, m = SHIPPED[1]
    c = cli("identify", "--length", 2.5, "--data", path, "--tip-mass", m, "--modes", 3, "--bootstrap", 10,
            "--beam-mass", 0.5125, "--beam-mass-sigma", 0.01)
    r = magmas.identify([load_csv(path)], [m], 2.5, modes=3, bootstrap=10, beam_mass=0.5125, beam_mass_sigma=0.01)
    assert_same_as_cli(r, c)
    assert r["records"][0]["frequencies_hz"].shape == (3,)
    assert r["beam_mass"] == 0.5125 and r["beam_mass_residual"] is not None


def test_frequency_sets_match_cli(cli):
    # The paper's bare load with rhoA known (README), and the same bare set alone: only the ratio.
    c = cli("identify", "--length", 2.5, "--frequencies", "1.44,8.98", "--rhoA", 0.205)
    r = magmas.identify([], None, 2.5, frequencies=[[1.44, 8.98]], rhoA=0.205)
    assert_same_as_cli(r, c)
    assert r["identifiable"]
    c = cli("identify", "--length", 2.5, "--frequencies", "1.44,8.98", "--frequency-sigma", 0.02)
    r = magmas.identify([], None, 2.5, frequencies=[[1.44, 8.98]], frequency_sigma=0.02)
    assert_same_as_cli(r, c)
    # Not identifiable is a status with the ratio, not an exception.
    assert r["status"] == "not_identifiable" and not r["success"]
    assert r["EI"] is None and r["rhoA"] is None and r["ratio_EI_over_rhoA"] > 0
    # A record and a frequency set together (records first in tip_masses).
    c = cli("identify", "--length", 2.5, "--data", SHIPPED[0][0], "--frequencies", "0.46,6.3",
            "--tip-mass", 0.5, "--tip-mass", 1.0, "--static-load", 1.0, "--static-deflection", 0.1)
    r = magmas.identify([SHIPPED[0][0]], [0.5, 1.0], 2.5, frequencies=[[0.46, 6.3]], static_load=1.0,
                        static_deflection=0.1)
    assert_same_as_cli(r, c)
    assert [x["kind"] for x in r["records"]] == ["record", "frequencies"]


def test_synthetic_records_match_cli_and_recover_beam(cli, synthetic):
    signals, paths = synthetic
    c = cli("identify", "--length", SYN_L, "--data", paths[0], "--tip-mass", SYN_MASSES[0],
            "--data", paths[1], "--tip-mass", SYN_MASSES[1])
    r = magmas.identify(signals, SYN_MASSES, SYN_L, sample_rate=200.0)
    assert_same_as_cli(r, c)
    assert r["status"] == "ok"
    # Recovery of the beam the records were made from (analytic model, independent of the
    # library): within 3 reported sigma (the bootstrap sigma of the spectrum propagated through
    # the fit; 3 sigma is a 0.3 % false-alarm rate for a Gaussian estimator; the seeds are fixed),
    # and within 0.1 % (what 1 % noise on 25 s records allows).
    assert abs(r["EI"] - SYN_EI) < 3 * r["EI_sigma"]
    assert abs(r["rhoA"] - SYN_RHOA) < 3 * r["rhoA_sigma"]
    assert r["EI"] == pytest.approx(SYN_EI, rel=1e-3)
    assert r["rhoA"] == pytest.approx(SYN_RHOA, rel=1e-3)
    for rec, m in zip(r["records"], SYN_MASSES):
        f = cantilever_tip_mass_hz(SYN_EI, SYN_RHOA, SYN_L, m, 2)
        np.testing.assert_allclose(rec["frequencies_hz"], f, rtol=2e-3)
        np.testing.assert_allclose(rec["damping_ratio"], SYN_ZETA, rtol=0.1)
    # (N, 2) [t, signal] arrays give the same as signals with sample_rate.
    t = np.arange(signals[0].size) / 200.0
    r2 = magmas.identify([np.column_stack([t, s]) for s in signals], SYN_MASSES, SYN_L)
    assert r2["EI"] == pytest.approx(r["EI"], rel=1e-12)


def test_spectrum_matches_cli_peaks(cli, synthetic):
    path, m = SHIPPED[0]
    c = cli("identify", "--length", 2.5, "--data", path, "--tip-mass", m)["records"][0]
    s = magmas.spectrum(load_csv(path))
    for k in ["frequency_hz", "frequency_sigma_hz", "damped_frequency_hz", "damping_ratio", "damping_sigma",
              "peak_to_floor", "prominence"]:
        np.testing.assert_allclose(s["peaks"][k], [p[k] for p in c["peaks"]], rtol=1e-12, err_msg=k)
    assert s["frequency_hz"].shape == s["power"].shape and s["frequency_hz"][0] == 0.0
    assert s["bin_width_hz"] == pytest.approx(c["bin_width_hz"], rel=1e-12)
    # The synthetic record: the peaks at the analytic frequencies, the power maximal near mode 1.
    signals, _ = synthetic
    s = magmas.spectrum(signals[0], 200.0, modes=2, bootstrap=0)
    f = cantilever_tip_mass_hz(SYN_EI, SYN_RHOA, SYN_L, SYN_MASSES[0], 2)
    np.testing.assert_allclose(s["peaks"]["frequency_hz"], f, rtol=2e-3)
    assert abs(s["frequency_hz"][np.argmax(s["power"])] - f[0]) < 2 * s["bin_width_hz"]
    assert s["bootstrap_replicas"] == 0


def test_non_identifiable_record_is_a_status(synthetic):
    # One record taken as a bare beam: EI / rhoA only, with a misfit (a wrong model) warning.
    signals, _ = synthetic
    r = magmas.identify([signals[0]], None, SYN_L, sample_rate=200.0)
    assert r["status"] == "not_identifiable" and r["EI"] is None and r["ratio_sigma"] > 0


@pytest.mark.parametrize("call, match", [
    (lambda s: magmas.identify([np.array([])], [0.5], 2.5, sample_rate=200.0), r"records\[0\]"),
    (lambda s: magmas.identify([s[:10]], [0.5], 2.5, sample_rate=200.0), r"records\[0\].*16"),
    (lambda s: magmas.identify([np.where(np.arange(s.size) == 7, np.nan, s)], [0.5], 2.5, sample_rate=200.0),
     r"records\[0\]: sample 7"),
    (lambda s: magmas.identify([s], [0.5], 2.5), r"records\[0\].*sample_rate"),  # 1-D without a rate
    (lambda s: magmas.identify([s.reshape(-1, 1, 1)], [0.5], 2.5, sample_rate=200.0), r"records\[0\].*dimensions"),
    (lambda s: magmas.identify([np.column_stack([np.arange(s.size) ** 1.5, s])], [0.5], 2.5),
     r"records\[0\].*constant step"),
    (lambda s: magmas.identify([s], [0.5], 2.5, sample_rate=-1.0), r"sample_rate"),
    (lambda s: magmas.identify([s], [-0.5], 2.5, sample_rate=200.0), r"tip_masses\[0\]"),
    (lambda s: magmas.identify([s, s], [0.5], 2.5, sample_rate=200.0), r"tip_masses: 1 value"),
    (lambda s: magmas.identify([s], [0.5], -2.5, sample_rate=200.0), r"length"),
    (lambda s: magmas.identify([], None, 2.5), r"records, frequencies"),
    (lambda s: magmas.identify([], None, 2.5, frequencies=[[1.4, float("nan")]]), r"frequencies\[0\]\[1\]"),
    (lambda s: magmas.identify([s], [0.5], 2.5, sample_rate=200.0, modes=0), r"modes"),
    (lambda s: magmas.identify([s], [0.5], 2.5, sample_rate=200.0, beam_mass=0.5, rhoA=0.2), r"beam_mass, rhoA"),
    (lambda s: magmas.identify([s], [0.5], 2.5, sample_rate=200.0, tip_position=3.0), r"tip_position"),
    (lambda s: magmas.identify([s], [0.5], 2.5, sample_rate=200.0, static_load=1.0), r"static_load"),
    (lambda s: magmas.identify(["/nonexistent.csv"], [0.5], 2.5), r"records\[0\]"),
    (lambda s: magmas.spectrum(s[:100], 200.0, modes=2), r"signal"),  # too short for mode 1
    (lambda s: magmas.identify(s, [0.5], 2.5, sample_rate=200.0), r"records: .*single array"),
    (lambda s: magmas.identify([["a", "b"]], [0.5], 2.5), r"records\[0\]: expected a numpy array"),
])
def test_bad_input_raises_value_error(synthetic, call, match):
    with pytest.raises(ValueError, match=match):
        call(synthetic[0][0])
