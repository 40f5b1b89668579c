//! Designs of every family for the tests: asymmetric ones (no symmetry to
//! hide an error behind) and symmetric ones, and the published 3-RPR with
//! six assembly modes.
#![allow(dead_code)]

use isoloci::Design;
use isoloci::kinematics::design::{Legs, Shorthand};
use isoloci::kinematics::geometry::{Rail, V2};
use isoloci::kinematics::legs::{PrrLeg, RprLeg, RrrLeg};

fn v(x: f64, y: f64) -> V2 {
    V2::new(x, y)
}

/// A 3-PRR whose rails, links and platform share no symmetry.
pub fn asymmetric_prr() -> Design {
    let leg = |c: V2, deg: f64, l: f64| PrrLeg {
        rail: Rail::through(c, f64::to_radians(deg)),
        l,
        stroke: None,
    };
    Design::mechanism(
        Legs::Prr([
            leg(v(0.1, 1.1), 170.0, 2.1),
            leg(v(-0.9, -0.4), 295.0, 1.8),
            leg(v(0.95, -0.6), 65.0, 2.3),
        ]),
        [v(0.0, 0.9), v(-0.8, -0.45), v(0.7, -0.5)],
        None,
    )
    .unwrap()
}

/// The paper's 3-PRR (R/r = 2, l/r = 2) with a stroke: its reach depends
/// on the working mode.
pub fn stroked_prr() -> Design {
    Design::new(1.0, 2.0, 1.0)
        .unwrap()
        .with_stroke(Some([-1.5, 2.5]))
        .unwrap()
}

/// An asymmetric 3-PRR with strokes on two legs.
pub fn asymmetric_stroked_prr() -> Design {
    let Legs::Prr(mut legs) = *asymmetric_prr().legs() else {
        unreachable!()
    };
    legs[0].stroke = Some([-1.0, 2.0]);
    legs[2].stroke = Some([-2.5, 0.5]);
    Design::mechanism(Legs::Prr(legs), asymmetric_prr().platform().points(), None).unwrap()
}

/// A symmetric 3-RPR, platform turned 20° from the base.
pub fn symmetric_rpr() -> Design {
    Design::symmetric(&Shorthand::Rpr {
        r: 1.0,
        big_r: 3.0,
        stroke: [1.0, 4.0],
        offset: 20f64.to_radians(),
        char_len: None,
    })
    .unwrap()
}

/// An asymmetric 3-RPR.
pub fn asymmetric_rpr() -> Design {
    let leg = |a: V2, lo: f64, hi: f64| RprLeg { a, stroke: [lo, hi] };
    Design::mechanism(
        Legs::Rpr([
            leg(v(0.2, 3.1), 1.2, 4.0),
            leg(v(-2.8, -1.4), 0.9, 3.6),
            leg(v(2.6, -1.9), 1.4, 4.4),
        ]),
        [v(0.0, 0.9), v(-0.8, -0.45), v(0.7, -0.5)],
        None,
    )
    .unwrap()
}

/// The 3-RPR with six real assembly modes of Gosselin and Merlet's
/// example, as used in the literature on cuspidal 3-RPR (`docs/model.md`,
/// "Literature checks"): base A1 = (0, 0), A2 = (15.91, 0), A3 = (0, 10);
/// platform beta1 = (0, 0), beta2 = (17.04, 0), beta3 = 20.84·(cos 0.882603,
/// sin 0.882603).
pub fn six_mode_rpr() -> Design {
    let leg = |a: V2| RprLeg { a, stroke: [1.0, 40.0] };
    let t: f64 = 0.882603;
    Design::mechanism(
        Legs::Rpr([leg(v(0.0, 0.0)), leg(v(15.91, 0.0)), leg(v(0.0, 10.0))]),
        [v(0.0, 0.0), v(17.04, 0.0), v(20.84 * t.cos(), 20.84 * t.sin())],
        None,
    )
    .unwrap()
}

/// A symmetric 3-RRR.
pub fn symmetric_rrr() -> Design {
    Design::symmetric(&Shorthand::Rrr {
        r: 0.5,
        big_r: 2.0,
        lengths: [1.2, 1.0],
        offset: 0.0,
        char_len: None,
    })
    .unwrap()
}

/// An asymmetric 3-RRR.
pub fn asymmetric_rrr() -> Design {
    let leg = |a: V2, l1: f64, l2: f64| RrrLeg { a, l1, l2 };
    Design::mechanism(
        Legs::Rrr([
            leg(v(0.0, 2.2), 1.3, 1.1),
            leg(v(-1.9, -1.0), 1.2, 1.0),
            leg(v(2.0, -1.2), 1.4, 1.2),
        ]),
        [v(0.0, 0.5), v(-0.45, -0.25), v(0.4, -0.3)],
        None,
    )
    .unwrap()
}

/// Every test design but the paper's, with a name for messages.
pub fn every_family() -> Vec<(&'static str, Design)> {
    vec![
        ("asymmetric PRR", asymmetric_prr()),
        ("stroked PRR", stroked_prr()),
        ("asymmetric stroked PRR", asymmetric_stroked_prr()),
        ("symmetric RPR", symmetric_rpr()),
        ("asymmetric RPR", asymmetric_rpr()),
        ("symmetric RRR", symmetric_rrr()),
        ("asymmetric RRR", asymmetric_rrr()),
    ]
}
