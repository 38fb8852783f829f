//! Two states in the lanes of `f64x2` vectors, as the generated batch modules evaluate them
//! (docs/model.md §16): the states' arrays into lanes, each lane's matrices out, and each
//! regular lane's result with the scalar function answering for the others.

use nalgebra::{SMatrix, Vector3};
use wide::f64x2;

/// Two states' arrays as one array of lanes: lane l of element i is element i of state l.
#[inline(always)]
pub fn into_lanes<const K: usize>(states: &[[f64; K]; 2]) -> [f64x2; K] {
    core::array::from_fn(|i| f64x2::new([states[0][i], states[1][i]]))
}

/// Lane l of a matrix of lanes: state l's matrix.
#[inline(always)]
pub fn lane<const R: usize, const C: usize>(
    m: &SMatrix<f64x2, R, C>,
    l: usize,
) -> SMatrix<f64, R, C> {
    m.map(|x| x.to_array()[l])
}

/// Two states' results: `lane(l)` where bit l of `regular` is set (lane l passed every check),
/// else `scalar(l)`, the scalar function, which reports the error.
#[inline(always)]
pub fn lanes_or_scalar<T, E>(
    regular: i32,
    lane: impl Fn(usize) -> T,
    scalar: impl Fn(usize) -> Result<T, E>,
) -> [Result<T, E>; 2] {
    let result = |l: usize| {
        if regular & (1 << l) != 0 {
            Ok(lane(l))
        } else {
            scalar(l)
        }
    };
    [result(0), result(1)]
}

/// The accelerations (33) of each lane of `x` whose bit of `regular` is set (bit l: lane l passed
/// every check), `None` for the others.
#[inline(always)]
pub fn lane_accelerations(x: &[f64x2; 3], regular: i32) -> [Option<Vector3<f64>>; 2] {
    let [a, b, c] = x.map(|v| v.to_array());
    [
        (regular & 1 != 0).then(|| Vector3::new(a[0], b[0], c[0])),
        (regular & 2 != 0).then(|| Vector3::new(a[1], b[1], c[1])),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_l_holds_state_l() {
        let x = into_lanes(&[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(x[1].to_array(), [2.0, 5.0]);
        let accelerations = lane_accelerations(&x, 0b10);
        assert_eq!(accelerations, [None, Some(Vector3::new(4.0, 5.0, 6.0))]);
        assert_eq!(
            lane_accelerations(&x, 0b11)[0],
            Some(Vector3::new(1.0, 2.0, 3.0))
        );
    }

    #[test]
    fn an_irregular_lane_is_answered_by_the_scalar_function() {
        let m = SMatrix::<f64x2, 2, 1>::new(f64x2::new([1.0, 2.0]), f64x2::new([3.0, 4.0]));
        assert_eq!(lane(&m, 1), SMatrix::<f64, 2, 1>::new(2.0, 4.0));
        let results = lanes_or_scalar(0b01, |l| lane(&m, l), Err::<_, usize>);
        assert_eq!(results, [Ok(SMatrix::<f64, 2, 1>::new(1.0, 3.0)), Err(1)]);
        let both = lanes_or_scalar(0b11, |l| l, |_| Err::<usize, ()>(()));
        assert_eq!(both, [Ok(0), Ok(1)]);
    }
}
