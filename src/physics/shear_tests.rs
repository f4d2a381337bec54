//! Tests of the shear-displacement law ([`super`]).
use super::*;
use crate::physics::load;

const L: f64 = 1.31;
const EPS: f64 = 1e-3;
/// The finest rule's tolerance.
const RTOL: f64 = 1e-12;

fn err(a: ForceCoefficients, b: ForceCoefficients) -> f64 {
    (a.x - b.x).abs() + (a.y - b.y).abs() + (a.m - b.m).abs() / L
}

/// Turning, straight, reversing, a stopped sprocket, a pivot.
const CASES: [(f64, f64, f64, f64); 6] = [
    (0.05, 0.1, 0.4, 3.0),
    (-0.3, 0.02, -0.9, -2.0),
    (0.2, 0.5, 1e-9, 1.0),
    (0.01, -0.2, 0.8, 0.0),
    (0.0, 0.0, 1.2, -0.5),
    (0.4, 0.0, 0.0, 0.4),
];

#[test]
fn the_continuous_limit_is_the_limit_of_the_sections() {
    // Sections converge at second order: Richardson on 20000 and 40000 is the limit to
    // about 1e-10; the graded rule must meet it for linear and triangular loads. (A stopped
    // belt's boundary layer, K eps / |V_s| ~ 1e-4 m, is thinner than such sections: the
    // reference's rule checks that case.)
    let mut worst = 0.0f64;
    for (u_s, v, r, belt) in CASES.into_iter().filter(|c| c.3 != 0.0) {
        let k = Sliding { u_s, v, r };
        let belt = Belt::new(belt, EPS, 0.025, RTOL);
        for x_p in [0.0, 0.3, -L / 3.0, 0.8, -1.1] {
            let exact = coefficients(k, &belt, L, 0, EPS, x_p);
            let s = |n| coefficients(k, &belt, L, n, EPS, x_p);
            let (a, b) = (s(20000), s(40000));
            let rich = ForceCoefficients {
                x: (4.0 * b.x - a.x) / 3.0,
                y: (4.0 * b.y - a.y) / 3.0,
                m: (4.0 * b.m - a.m) / 3.0,
            };
            let e = err(exact, rich);
            worst = worst.max(e);
            assert!(
                e < 1e-8,
                "{k:?} {belt:?} {x_p}: {e:e} ({exact:?} vs {rich:?})"
            );
        }
    }
    eprintln!("continuous shear vs extrapolated sections: worst {worst:e}");
}

#[test]
fn a_vanishing_shear_modulus_is_coulombs_law() {
    for (u_s, v, r, belt) in CASES {
        let k = Sliding { u_s, v, r };
        for n in [0, 9] {
            for x_p in [0.0, 0.3, 0.9] {
                let coulomb = load::coefficients(k, L, n, EPS, x_p);
                let errs = [1e-3, 1e-9].map(|m| {
                    err(
                        coefficients(k, &Belt::new(belt, EPS, m, RTOL), L, n, EPS, x_p),
                        coulomb,
                    )
                });
                // Down with K (the sheared fraction near the entry is ~ K |Rs omega| / |V_s|)
                // to the quadrature's own error against the closed form (< 1e-8).
                assert!(
                    errs[1] < 1e-8 && errs[1] <= errs[0] + 1e-10,
                    "{k:?} {n} {x_p}: {errs:?}"
                );
            }
        }
    }
}

#[test]
fn the_law_is_finite_and_continuous_when_the_sprocket_stops_and_reverses() {
    for (u_s, v, r, _) in CASES {
        let k = Sliding { u_s, v, r };
        for n in [0, 10] {
            let at = |w: f64| coefficients(k, &Belt::new(w, EPS, 0.025, RTOL), L, n, EPS, 0.2);
            let (stop, ahead, back) = (at(0.0), at(1e-9), at(-1e-9));
            for c in [stop, ahead, back] {
                assert!(c.x.is_finite() && c.y.is_finite() && c.m.is_finite());
                assert!(c.x.abs() <= 1.0 && c.y.abs() <= 1.0 && c.m.abs() <= L);
            }
            // Stopped, both ends count alike (Belt::minor = 1/2): no jump where the belt
            // reverses.
            assert!(err(ahead, back) < 1e-13, "{k:?} {n}: {ahead:?} {back:?}");
            assert!(err(stop, ahead) < 1e-12);
        }
    }
}

/// The coefficients over `[x0, x1]` by adaptive bisection (12 points against its two
/// halves, to 1e-15 a panel), cut at the reversal, 1 to 1000 widths `A / |r|` either side of
/// it and 1 to 30 build-up lengths from each end (where bisection would not look): a reference
/// for the graded rule that knows nothing of its grading.
fn adaptive(k: Sliding, belt: &Belt<f64>, x_p: f64) -> ForceCoefficients {
    let (front, x0, x1) = if x_p.abs() <= L / 3.0 {
        (true, -L, L)
    } else {
        triangular_contact(x_p, L)
    };
    let dens = |x: f64| {
        if x_p.abs() <= L / 3.0 {
            0.5 / L + x * x_p * 1.5 / (L * L * L)
        } else {
            let d = if front { x - x0 } else { x1 - x };
            d * 2.0 / ((x1 - x0) * (x1 - x0))
        }
    };
    let ends = belt.ends(k, L);
    let a_eps = k.u_s.hypot(EPS);
    let rule = |lo: f64, hi: f64| {
        // 12-point Gauss-Legendre on [lo, hi].
        let mut c = ForceCoefficients::default();
        let (mid, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        for &(t, w) in &GL12 {
            for x in [mid - half * t, mid + half * t] {
                // The element's force against its sliding (u_s, s), sheared by f.
                let s = k.v + k.r * x;
                let q = belt.factor(k, L, &ends, x) * dens(x) * half * w / a_eps.hypot(s);
                c.x -= k.u_s * q;
                c.y -= s * q;
                c.m -= s * x * q;
            }
        }
        c
    };
    fn bisect(
        rule: &dyn Fn(f64, f64) -> ForceCoefficients,
        lo: f64,
        hi: f64,
        whole: ForceCoefficients,
        depth: u32,
    ) -> ForceCoefficients {
        let mid = 0.5 * (lo + hi);
        let (a, b) = (rule(lo, mid), rule(mid, hi));
        if depth > 60 || err(affine(a, b, 1.0), whole) < 1e-15 {
            return affine(a, b, 1.0);
        }
        affine(
            bisect(rule, lo, mid, a, depth + 1),
            bisect(rule, mid, hi, b, depth + 1),
            1.0,
        )
    }
    let (xs, w) = (-k.v / k.r, a_eps / k.r.abs());
    let mut cuts = vec![x0, x1, xs];
    for g in [1.0, 1e1, 1e2, 1e3] {
        cuts.extend([xs - g * w, xs + g * w]);
    }
    for end in [-L, L] {
        let width = belt.speed * belt.modulus / k.u_s.hypot(k.v + k.r * end);
        for g in [1.0, 3.0, 10.0, 30.0] {
            cuts.push(end - g * width * end.signum());
        }
    }
    cuts.retain(|&c| c >= x0 && c <= x1);
    cuts.sort_by(f64::total_cmp);
    cuts.windows(2)
        .map(|w| bisect(&rule, w[0], w[1], rule(w[0], w[1]), 0))
        .fold(ForceCoefficients::default(), |t, c| affine(t, c, 1.0))
}

/// `n` random states: slidings and belt speeds over decades, both signs; shear moduli
/// 1 um to 0.16 m; each with a centre of pressure (linear and triangular loads).
fn random_states(n: usize) -> Vec<(Sliding, f64, f64, f64)> {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let decade = |(a, b): (f64, f64), lo: f64, hi: f64| {
        let sign = if a < 0.5 { -1.0 } else { 1.0 };
        sign * 10f64.powf(lo + (hi - lo) * b)
    };
    (0..n)
        .map(|_| {
            let mut pair = || (uniform(), uniform());
            let k = Sliding {
                u_s: decade(pair(), -5.0, 0.5),
                v: decade(pair(), -4.0, 0.5),
                r: decade(pair(), -6.0, 0.7),
            };
            let rs_omega = decade(pair(), -4.0, 1.0);
            let modulus = 10f64.powf(-6.0 + 5.2 * uniform());
            let x_p = [0.0, 0.3, -L / 3.0, 0.8, -1.1][(uniform() * 5.0) as usize];
            (k, rs_omega, modulus, x_p)
        })
        .collect()
}

#[test]
fn the_quadrature_follows_the_tolerance() {
    // Against adaptive quadrature to 1e-15 a panel, the error stays below a tenth of the
    // tolerance the rule was chosen for, from 1e-2 to 1e-10 (the finest rule's 1.3e-12 is
    // not below a tenth of 1e-11).
    let states = random_states(400);
    let reference: Vec<_> = states
        .iter()
        .map(|&(k, w, m, x_p)| adaptive(k, &Belt::new(w, EPS, m, RTOL), x_p))
        .collect();
    for rtol in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10] {
        let mut worst = (0.0f64, String::new());
        for (&(k, w, m, x_p), &exact) in states.iter().zip(&reference) {
            let belt = Belt::new(w, EPS, m, rtol);
            let e = err(coefficients(k, &belt, L, 0, EPS, x_p), exact);
            if e > worst.0 {
                worst = (e, format!("{k:?} {w} {m} {x_p}"));
            }
        }
        let n = 2 * rule_for(rtol).len(); // at K >= 5 mm
        eprintln!(
            "rtol {rtol:e}, {n} points a panel: worst {:e} at {}",
            worst.0, worst.1
        );
        assert!(worst.0 < rtol / 10.0, "{rtol:e}: {worst:?}");
    }
}

#[test]
fn the_rule_is_continuous_where_its_features_cross_the_contact() {
    // With the coarsest rule (error ~1e-4, so a rule that switched would jump by about
    // that): steps of 1e-9 in the state move the coefficients by at most a slope's worth
    // where the reversal leaves the contact, where r and where the belt's speed change sign.
    let sweep = |at: &dyn Fn(f64) -> ForceCoefficients, around: f64| {
        let mut worst = 0.0f64;
        for i in -500..500 {
            let h = 1e-9;
            let x = around + i as f64 * h;
            worst = worst.max(err(at(x + h), at(x)));
        }
        worst
    };
    let rtol = 1e-2;
    for x_p in [0.0, 0.9] {
        // v = -r xs: the reversal at the front end, then beyond it.
        let r = 0.7;
        let at = |v: f64| {
            let belt = Belt::new(2.0, EPS, 0.025, rtol);
            coefficients(Sliding { u_s: 0.05, v, r }, &belt, L, 0, EPS, x_p)
        };
        let jump = sweep(&at, -r * L);
        assert!(jump < 1e-7, "reversal at the end, {x_p}: {jump:e}");
        let at = |r: f64| {
            let belt = Belt::new(2.0, EPS, 0.025, rtol);
            coefficients(
                Sliding {
                    u_s: 0.05,
                    v: 0.1,
                    r,
                },
                &belt,
                L,
                0,
                EPS,
                x_p,
            )
        };
        let jump = sweep(&at, 0.0);
        assert!(jump < 1e-7, "r through 0, {x_p}: {jump:e}");
        let at = |w: f64| {
            let belt = Belt::new(w, EPS, 0.025, rtol);
            let k = Sliding {
                u_s: 1e-4,
                v: 1e-4,
                r: 1e-3,
            };
            coefficients(k, &belt, L, 0, EPS, x_p)
        };
        let jump = sweep(&at, 0.0);
        assert!(jump < 1e-7, "belt reversing, {x_p}: {jump:e}");
    }
}

/// `(u_s, v, r, Rs omega, x_p, [x, y, m])`.
type Case = (f64, f64, f64, f64, f64, [f64; 3]);

/// The reference's graded continuous limit
/// (24-point Gauss-Legendre), printed by tests/reference/shear_coefficients.py.
#[rustfmt::skip]
#[allow(clippy::excessive_precision)]
const REFERENCE: &[Case] = &[
    (0.05, 0.1, 0.4, 3.0, 0.0, [-0.283985828545627, -0.13976703728144602, -0.5578712207340875]),
    (0.05, 0.1, 0.4, 3.0, 0.3, [-0.2559146090778784, -0.4323397886716207, -0.5269309922908798]),
    (0.05, 0.1, 0.4, 3.0, -0.4366666666666667, [-0.3248450479931278, 0.28608885640869713, -0.6029064421347565]),
    (0.05, 0.1, 0.4, 3.0, 0.8, [-0.13007364466435484, -0.8292675655572025, -0.6117445141351038]),
    (0.05, 0.1, 0.4, 3.0, -1.1, [-0.15044698562697217, 0.987940458310286, -1.087493495544028]),
    (-0.3, 0.02, -0.9, -2.0, 0.0, [0.5246236908249493, -0.0010232649299205532, 0.5680601856173283]),
    (-0.3, 0.02, -0.9, -2.0, 0.3, [0.5305589477083028, 0.2968930377654907, 0.5799566824973964]),
    (-0.3, 0.02, -0.9, -2.0, -0.4366666666666667, [0.5159845946947349, -0.4346569944087971, 0.5507441734918955]),
    (-0.3, 0.02, -0.9, -2.0, 0.8, [0.45018099365504666, 0.8345942981164345, 0.7379324536471156]),
    (-0.3, 0.02, -0.9, -2.0, -1.1, [0.25829802356739534, -0.8369729042205287, 0.9021440114906286]),
    (0.2, 0.5, 1e-09, 1.0, 0.0, [-0.36480945454172636, -0.9120236363127405, 0.020787663942989015]),
    (0.2, 0.5, 1e-09, 1.0, 0.3, [-0.36044866007581877, -0.9011216506774686, -0.2439607796698565]),
    (0.2, 0.5, 1e-09, 1.0, -0.4366666666666667, [-0.37115683315321396, -0.9278920820707474, 0.4061437318683532]),
    (0.2, 0.5, 1e-09, 1.0, 0.8, [-0.34953645861800603, -0.8738411478923481, -0.6736665611648527]),
    (0.2, 0.5, 1e-09, 1.0, -1.1, [-0.3713900367313654, -0.9284750897857683, 1.0213225987586978]),
    (0.01, -0.2, 0.8, 0.0, 0.0, [-0.05077959614376705, 0.19083058887963655, -0.6308568845279781]),
    (0.01, -0.2, 0.8, 0.0, 0.3, [-0.056186370228873794, -0.14001912621574258, -0.628703820031434]),
    (0.01, -0.2, 0.8, 0.0, -0.4366666666666667, [-0.04290973608655613, 0.6724007297406884, -0.6339907895173924]),
    (0.01, -0.2, 0.8, 0.0, 0.8, [-0.05370284406909219, -0.8106624048866282, -0.7819261170150751]),
    (0.01, -0.2, 0.8, 0.0, -1.1, [-0.009381741220157554, 0.9999549098371355, -1.0999520516746277]),
    (0.0, 0.0, 1.2, -0.5, 0.0, [-0.0, -0.0030532593802012897, -0.6510228108563768]),
    (0.0, 0.0, 1.2, -0.5, 0.3, [-0.0, -0.34447889295093664, -0.6537371755135566]),
    (0.0, 0.0, 1.2, -0.5, -0.4366666666666667, [-0.0, 0.493910718372758, -0.6470719022998151]),
    (0.0, 0.0, 1.2, -0.5, 0.8, [-0.0, -0.9586441840951283, -0.8030312590730527]),
    (0.0, 0.0, 1.2, -0.5, -1.1, [-0.0, 0.9749288787283336, -1.0673561153084759]),
    (0.4, 0.0, 0.0, 0.4, 0.0, [-0.9904564228279228, -0.0, -0.0]),
    (0.4, 0.0, 0.0, 0.4, 0.3, [-0.9840270005260048, -0.0, -0.0]),
    (0.4, 0.0, 0.0, 0.4, -0.4366666666666667, [-0.9998148041784928, -0.0, -0.0]),
    (0.4, 0.0, 0.0, 0.4, 0.8, [-0.9678562854022302, -0.0, -0.0]),
    (0.4, 0.0, 0.0, 0.4, -1.1, [-0.9999968750146484, -0.0, -0.0]),
    (0.0001, 0.3, -2.0, 0.05, 0.0, [-0.0003264246806227482, -0.11465967249910042, 0.6462073409033514]),
    (0.0001, 0.3, -2.0, 0.05, 0.3, [-0.00034909681314510205, 0.22424051211311102, 0.6456166820419317]),
    (0.0001, 0.3, -2.0, 0.05, -0.4366666666666667, [-0.0002934241321735442, -0.6079477189902083, 0.647067077690529]),
    (0.0001, 0.3, -2.0, 0.05, 0.8, [-0.0002823879041616424, 0.882501155098541, 0.7961812930029746]),
    (0.0001, 0.3, -2.0, 0.05, -1.1, [-4.062589929254314e-05, -0.9999999152231431, 1.0999999101361375]),
    (0.5, -0.01, 0.02, -4.0, 0.0, [-0.9233264758246189, 0.015072451782746696, -0.017291519416223863]),
    (0.5, -0.01, 0.02, -4.0, 0.3, [-0.9678266500622964, 0.0060040015324107805, -0.014691059468099139]),
    (0.5, -0.01, 0.02, -4.0, -0.4366666666666667, [-0.8585539999897778, 0.028272084924902317, -0.021076633340716515]),
    (0.5, -0.01, 0.02, -4.0, 0.8, [-0.999676978960641, -0.011998107026509301, -0.014797214880954153]),
    (0.5, -0.01, 0.02, -4.0, -1.1, [-0.5575859941277272, 0.03418467984740623, -0.03574106673073642]),
];

#[test]
fn the_continuous_limit_agrees_with_the_references_graded_rule() {
    let mut worst = 0.0f64;
    for &(u_s, v, r, belt, x_p, [x, y, m]) in REFERENCE {
        let c = coefficients(
            Sliding { u_s, v, r },
            &Belt::new(belt, EPS, 0.025, RTOL),
            L,
            0,
            EPS,
            x_p,
        );
        let e = err(c, ForceCoefficients { x, y, m });
        worst = worst.max(e);
        assert!(
            e < 1e-8,
            "{u_s} {v} {r} {belt} {x_p}: {e:e} {c:?} vs {x} {y} {m}"
        );
    }
    eprintln!("continuous shear vs the reference: worst {worst:e}");
}

#[test]
fn a_contact_collapsed_to_an_end_keeps_its_nodes_in_it() {
    // The centre of pressure at an end (a track lifting): a triangular contact some 1e-12 m
    // long, shorter than the rounding of 1 + anything, where the nodes' places must still be
    // right relative to it: within a tenth of the finest rule's tolerance 1e-10 (the nodes'
    // coordinates near the end resolve such a contact only to about 1e-4 of its length).
    for (u_s, v, r, belt) in CASES {
        let k = Sliding { u_s, v, r };
        let belt = Belt::new(belt, EPS, 0.025, RTOL);
        for x_p in [-(L - 1.3e-12), L - 1.3e-12] {
            let (got, want) = (
                coefficients(k, &belt, L, 0, EPS, x_p),
                adaptive(k, &belt, x_p),
            );
            let e = err(got, want);
            assert!(e < 1e-11, "{k:?} {x_p}: {e:e} ({got:?} vs {want:?})");
        }
    }
}

#[test]
fn the_factors_at_once_are_each_points_bit_for_bit() {
    // Eight points across the contact, the entry end among them (its Simpson branch).
    for (u_s, v, r, belt) in CASES {
        let k = Sliding { u_s, v, r };
        let belt = Belt::new(belt, EPS, 0.025, 1e-6);
        let ends = belt.ends(k, L);
        let x = [-L, -0.9, -0.3, 0.0, 1e-9, 0.5, 1.2, L];
        let f = belt.factors(k, L, &ends, x);
        for (x, f) in x.into_iter().zip(f) {
            assert_eq!(
                f.to_bits(),
                belt.factor(k, L, &ends, x).to_bits(),
                "{k:?} {x}"
            );
        }
    }
}

/// Both builds of [`continuous`] on one state and contact, as bits (the portable one and the
/// AVX2 one), where the processor has AVX2: with the linear load's two densities and with the
/// triangular load's one (each its own instantiation, as [`coefficients`] takes them).
#[cfg(target_arch = "x86_64")]
fn both_builds<T: Real>(
    k: Sliding<T>,
    belt: &Belt<T>,
    contact: (f64, f64),
    bits: impl Fn(T) -> Vec<u64>,
) -> [Vec<u64>; 2] {
    let linear = |x: T| [T::cst(0.5 / L), x * (1.5 / (L * L * L))];
    let len2 = (contact.1 - contact.0) * (contact.1 - contact.0);
    let triangular = |x: T| [(x - contact.0) * (2.0 / len2)];
    let contact = (T::cst(contact.0), T::cst(contact.1));
    let all = |c: &[ForceCoefficients<T>]| -> Vec<u64> {
        c.iter()
            .flat_map(|c| [bits(c.x), bits(c.y), bits(c.m)].concat())
            .collect()
    };
    let portable = [
        all(&continuous_on(k, belt, L, EPS, contact, linear)),
        all(&continuous_on(k, belt, L, EPS, contact, triangular)),
    ];
    // SAFETY: the caller has checked that the processor has AVX2.
    let wide = unsafe {
        [
            all(&continuous_avx2(k, belt, L, EPS, contact, linear)),
            all(&continuous_avx2(k, belt, L, EPS, contact, triangular)),
        ]
    };
    [portable.concat(), wide.concat()]
}

#[cfg(target_arch = "x86_64")]
#[test]
fn the_avx2_build_of_the_continuous_limit_gives_the_portable_bits() {
    use crate::physics::dual::Dual;
    if !std::is_x86_feature_detected!("avx2") {
        eprintln!("this processor has no AVX2: the FMU takes the portable build only");
        return;
    }
    let mut compared = 0;
    for (k, w, m, x_p) in random_states(400) {
        let contact = if x_p.abs() <= L / 3.0 {
            (-L, L)
        } else {
            let (_, x0, x1) = triangular_contact(x_p, L);
            (x0, x1)
        };
        for rtol in [1e-2, 1e-6, 1e-10] {
            let [a, b] = both_builds(k, &Belt::new(w, EPS, m, rtol), contact, |x| {
                vec![x.to_bits()]
            });
            assert_eq!(a, b, "{k:?} {w} {m} {x_p} {rtol:e}");
            // With derivatives along u_s, v and r, as the Jacobian takes them.
            let kd = Sliding {
                u_s: Dual::<3>::variable(k.u_s, 0),
                v: Dual::variable(k.v, 1),
                r: Dual::variable(k.r, 2),
            };
            let belt = Belt::new(Dual::constant(w), EPS, m, rtol);
            let [a, b] = both_builds(kd, &belt, contact, |x| {
                std::iter::once(x.re)
                    .chain(x.eps)
                    .map(f64::to_bits)
                    .collect()
            });
            assert_eq!(a, b, "{k:?} {w} {m} {x_p} {rtol:e} (dual)");
            compared += 2;
        }
    }
    assert_eq!(compared, 2400);
}
