import numpy as np, time, warnings, logging
logging.disable(logging.WARNING)
from roadvib import profiles, vehicles, assessment
from roadvib.loads import window
from roadvib.ground import HalfSpace, Material
from roadvib.ground.site import geometry_of_loads, build_site
from roadvib.stochastic import RoughnessPSD, expected_passage
hs = HalfSpace(Material.from_velocities(150.0, 300.0, 1800.0, loss_factor=0.05))
veh = vehicles.city_bus()
v = 8.33; L = 60.0; dx = 0.02; cl = 0.2
rec = np.array([[30.0, 4.0], [30.0, 8.0]])
def prop(profile):
    loads = veh.axle_loads(profile, v, sampling_rate=200.0)
    return loads, window(loads, 10.0, 50.0, 10.0)
flat = profiles.flat(L, dx)
full, pflat = prop(flat)
site = build_site(geometry_of_loads(hs, pflat, rec, 50.0))
const = full.with_force(np.broadcast_to(full.static_force[:, None], full.force.shape).copy())
tl = window(const, 10.0, 50.0, 10.0); taper = tl.force[0] / tl.static_force[0]
psd = RoughnessPSD.iso8608("C", L, dx, contact_length=cl)
mean = site.response(pflat)
t0 = time.perf_counter()
ps = expected_passage(site, pflat, taper, veh, psd, mean, band_high=50.0)
t_spec = time.perf_counter() - t0
exp = ps.receiver_metrics()
N = 64
t0 = time.perf_counter()
ppv, bands = [], []
for seed in range(N):
    prof = profiles.iso8608("C", L, dx, seed=seed).enveloped(cl)
    _, pl = prop(prof)
    m = site.response(pl)
    met = assessment.receiver_metrics(m, 50.0)
    ppv.append(met["ppv_m_s"]); bands.append(met["band_velocity_m_s"]**2)
t_mc = time.perf_counter() - t0
ppv = np.array(ppv); bands = np.array(bands)
print(f"spectral {t_spec:.2f} s, MC {N} {t_mc:.2f} s")
nom = exp["band_nominal_hz"]
mc_db = 10*np.log10(bands.mean(0)); sp_db = 10*np.log10(exp["band_velocity_m_s"]**2)
for r in range(2):
    print("rec", r, "PPV mean mc", ppv[:, r].mean(), "spec", exp["ppv_m_s"][r])
    print("   p50 mc", np.median(ppv[:, r]), "spec", ps.ppv[r]["p50"], " p95 mc", np.quantile(ppv[:, r], 0.95), "spec", ps.ppv[r]["p95"], " p05", np.quantile(ppv[:,r],0.05), ps.ppv[r]["p05"])
    sel = (nom >= 2) & (nom <= 50)
    print("   band dB diff (spec - mc):", np.round((sp_db - mc_db)[r][sel], 2))
    ci = 1.96 * bands[:, r].std(0) / np.sqrt(N) / bands[:, r].mean(0) * 4.34
    print("   MC 95% CI dB:", np.round(ci[sel], 2))
