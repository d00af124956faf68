use super::tf::{poly_roots, poly_text, tustin};
use super::*;

fn thesis_8_16(dt: f64) -> Arx {
    Arx {
        order: 2,
        a: vec![1.8716, -0.8775],
        b: vec![0.1286, -0.1225],
        offset: 0.0,
        a_std: vec![0.0; 2],
        b_std: vec![0.0; 2],
        offset_std: 0.0,
        dt_s: dt,
        residual_rms: 0.0,
        equations: 0,
    }
}

#[test]
fn first_order_zoh_round_trip() {
    // G = 3/(s + 2), dt = 0.1: a = e^{−0.2}, b = 1.5 (1 − a).
    let a = (-0.2f64).exp();
    let arx = Arx {
        order: 1,
        a: vec![a],
        b: vec![1.5 * (1.0 - a)],
        ..thesis_8_16(0.1)
    };
    let tf = continuous_tf(&arx);
    assert_eq!(tf.method, Conversion::ZeroOrderHold);
    assert!((tf.denominator[1] - 2.0).abs() < 1e-12, "{tf}");
    assert!((tf.numerator[0] - 3.0).abs() < 1e-12, "{tf}");
}

#[test]
fn second_order_zoh_matches_a_known_discretisation() {
    // G = 1/((s + 1)(s + 2)) = 1/(s² + 3s + 2), ZOH at dt: poles e^{−dt}, e^{−2dt};
    // H(z) = (b1 z + b2)/((z − p1)(z − p2)) with the standard partial-fraction result.
    let dt = 0.1f64;
    let (p1, p2) = ((-dt).exp(), (-2.0 * dt).exp());
    // G = 1/(s+1) − 1/(s+2): ZOH gives (1 − p1)/(z − p1) − (1 − p2)/(2 (z − p2)).
    let (r1, r2) = (1.0 - p1, -(1.0 - p2) / 2.0);
    let b1 = r1 + r2;
    let b2 = -(r1 * p2 + r2 * p1);
    let arx = Arx {
        a: vec![p1 + p2, -p1 * p2],
        b: vec![b1, b2],
        ..thesis_8_16(dt)
    };
    let tf = continuous_tf(&arx);
    assert_eq!(tf.method, Conversion::ZeroOrderHold);
    assert!((tf.denominator[1] - 3.0).abs() < 1e-9, "{tf}");
    assert!((tf.denominator[2] - 2.0).abs() < 1e-9, "{tf}");
    assert!(tf.numerator[0].abs() < 1e-9, "{tf}");
    assert!((tf.numerator[1] - 1.0).abs() < 1e-9, "{tf}");
}

#[test]
fn tustin_keeps_the_static_gain() {
    let arx = thesis_8_16(0.2);
    let zoh = continuous_tf(&arx);
    let tus = tustin(&arx);
    let g = (0.1286 - 0.1225) / (1.0 - 1.8716 + 0.8775);
    assert!((zoh.dc_gain().unwrap() - g).abs() < 1e-9);
    assert!((tus.dc_gain().unwrap() - g).abs() < 1e-9);
}

#[test]
fn the_fallback_to_tustin_says_why() {
    // The README example's model before issue 9: poles 1.0286 and −0.99785.
    let arx = Arx {
        a: vec![0.030769, 1.0264],
        b: vec![-0.023953, 0.017106],
        ..thesis_8_16(0.1)
    };
    let (tf, why) = continuous_tf_explained(&arx);
    assert_eq!(tf.method, Conversion::Tustin);
    let why = why.unwrap();
    assert!(
        why.contains("z = -0.99785") && why.contains("negative real axis"),
        "{why}"
    );
    assert!(continuous_tf_explained(&thesis_8_16(0.2)).1.is_none());
    let first = Arx {
        order: 1,
        a: vec![-0.5],
        b: vec![1.0],
        ..thesis_8_16(0.1)
    };
    let (tf, why) = continuous_tf_explained(&first);
    assert_eq!(tf.method, Conversion::Tustin);
    assert!(why.unwrap().contains("z = -0.5"));
    let third = Arx {
        order: 3,
        a: vec![0.5, 0.1, 0.05],
        b: vec![1.0, 0.0, 0.0],
        ..thesis_8_16(0.1)
    };
    assert!(
        continuous_tf_explained(&third)
            .1
            .unwrap()
            .contains("orders 1 and 2")
    );
}

#[test]
fn poles_come_largest_first() {
    // z² − 0.5 z − 0.5 = (z − 1)(z + 0.5).
    let p = poly_roots(&[1.0, -0.5, -0.5]).unwrap();
    assert!(
        (p[0].re - 1.0).abs() < 1e-12 && (p[1].re + 0.5).abs() < 1e-12,
        "{p:?}"
    );
    let p = poly_roots(&[0.0, 2.0, 2.0, 1.0]).unwrap();
    assert!(
        p.iter().all(|p| (p.abs() - 0.5f64.sqrt()).abs() < 1e-12),
        "{p:?}"
    );
    assert_eq!(p[0].to_string(), "-0.5 + 0.5i");
}

#[test]
fn a_tail_that_does_not_move_has_no_fit() {
    let arx = Arx {
        order: 1,
        a: vec![0.5],
        b: vec![0.1],
        ..thesis_8_16(0.1)
    };
    // A constant output of 9.64881 (its mean is not exactly 9.64881 in floating point).
    let y = vec![9.64881; 40];
    let u = vec![207.0; 40];
    let f = validate(&arx, &y, &u, 10);
    assert!(
        f.rms.is_some() && f.fit_pct.is_none() && f.nrms_pct.is_none(),
        "{f:?}"
    );
}

#[test]
fn formats_polynomials() {
    assert_eq!(poly_text(&[1.0, 0.6534, 0.158]), "s^2 + 0.6534 s + 0.158");
    assert_eq!(poly_text(&[-0.67, 0.1628]), "−0.67 s + 0.1628");
    assert_eq!(sig(1234567.0), "1.2346e6");
}
