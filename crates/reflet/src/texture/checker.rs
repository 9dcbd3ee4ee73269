//! The procedural checkerboard: two values in alternating squares.
//!
//! In the texture's own coordinates (s, t) = (u, v) · `scale` + `offset`, the board has period 1 and
//! 2 × 2 cells per period: the cell of a point is (⌊2s⌋, ⌊2t⌋), and it holds `even` when
//! ⌊2s⌋ + ⌊2t⌋ is even, `odd` otherwise. So the cell at the origin's upper right, [0, ½)², is `even`,
//! and with `scale = 4` a unit quad shows 8 × 8 cells — the same as a 2 × 2 image of the two values
//! under nearest filtering (its bottom-left and top-right texels `even`).

use super::{Texel, UvTransform};
use glam::Vec2;

/// Two values in alternating squares of side ½ (in the texture's coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checkerboard<T> {
    /// The value of the cells whose indices sum to an even number, the one at the origin among them.
    pub even: T,
    /// The value of the other cells.
    pub odd: T,
    /// (u, v) → the board's coordinates.
    pub uv: UvTransform,
}

impl<T: Texel> Checkerboard<T> {
    /// The value at surface coordinates `uv`.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> T {
        let st = 2.0 * self.uv.apply(uv);
        // As i64, NaN gives 0 and huge values saturate: the parity is then arbitrary but defined.
        let cell = (st.x.floor() as i64).wrapping_add(st.y.floor() as i64);
        if cell & 1 == 0 { self.even } else { self.odd }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;

    #[test]
    fn cells_alternate_at_known_points() {
        let c = Checkerboard { even: 1.0f32, odd: 0.0, uv: UvTransform::IDENTITY };
        for (u, v, value) in [
            (0.25, 0.25, 1.0),   // cell (0, 0)
            (0.75, 0.25, 0.0),   // (1, 0)
            (0.25, 0.75, 0.0),   // (0, 1)
            (0.75, 0.75, 1.0),   // (1, 1)
            (1.25, 0.25, 1.0),   // (2, 0): period 1
            (-0.25, 0.25, 0.0),  // (−1, 0)
            (-0.25, -0.25, 1.0), // (−1, −1)
            (0.5, 0.0, 0.0),     // on an edge: the cell above and to the right, (1, 0)
        ] {
            assert_eq!(c.eval(Vec2::new(u, v)), value, "({u}, {v})");
        }
    }

    #[test]
    fn scale_and_offset_move_the_cells() {
        // scale 4: cells of side 1/8 in u and v.
        let c = Checkerboard {
            even: Rgb::ONE,
            odd: Rgb::ZERO,
            uv: UvTransform { scale: Vec2::splat(4.0), offset: Vec2::ZERO },
        };
        assert_eq!(c.eval(Vec2::new(0.0625, 0.0625)), Rgb::ONE);
        assert_eq!(c.eval(Vec2::new(0.1875, 0.0625)), Rgb::ZERO);
        assert_eq!(c.eval(Vec2::new(0.9375, 0.9375)), Rgb::ONE); // cell (7, 7)
        // An offset of half a period along u moves the board by one cell: the value flips.
        let shifted = Checkerboard { uv: UvTransform { scale: Vec2::ONE, offset: Vec2::new(0.5, 0.0) }, ..c };
        assert_eq!(shifted.eval(Vec2::new(0.25, 0.25)), Rgb::ZERO);
        for p in [Vec2::NAN, Vec2::splat(f32::INFINITY), Vec2::splat(-1e30)] {
            let _ = c.eval(p);
        }
    }
}
