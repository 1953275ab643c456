//! A regular height grid, triangulated exactly as parry's `HeightField` does, so that its analytic
//! height equals what a vertical ray cast onto the collider returns.

/// Heights on a regular grid of vertices, row-major in y (`heights[iy * nx + ix]`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeightGrid {
    /// Number of vertices along x.
    pub nx: usize,
    /// Number of vertices along y.
    pub ny: usize,
    /// Vertex spacing, m.
    pub resolution_m: f32,
    /// World (x, y) of vertex (0, 0), m: the grid's minimum corner.
    pub origin_m: [f32; 2],
    /// Vertex heights, m.
    pub heights_m: Vec<f32>,
}

impl HeightGrid {
    /// Samples `height(x, y)` at every vertex of an `nx` x `ny` grid.
    pub fn sample(
        nx: usize,
        ny: usize,
        resolution_m: f32,
        origin_m: [f32; 2],
        mut height: impl FnMut(f32, f32) -> f32,
    ) -> Self {
        let mut heights_m = Vec::with_capacity(nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                heights_m.push(height(
                    origin_m[0] + ix as f32 * resolution_m,
                    origin_m[1] + iy as f32 * resolution_m,
                ));
            }
        }
        Self {
            nx,
            ny,
            resolution_m,
            origin_m,
            heights_m,
        }
    }

    /// Size along x and y, m.
    pub fn extent_m(&self) -> [f32; 2] {
        [
            (self.nx - 1) as f32 * self.resolution_m,
            (self.ny - 1) as f32 * self.resolution_m,
        ]
    }

    fn h(&self, ix: usize, iy: usize) -> f32 {
        self.heights_m[iy * self.nx + ix]
    }

    /// Height at world (x, y), or `None` outside the grid.
    ///
    /// The grid is inserted into rapier rotated +90 degrees about x (parry heightfields are y-up), so
    /// parry's row axis z runs along world -y: parry's cell diagonal from (z1, x0) to (z0, x1) is, in
    /// world terms, from (x0, y0) to (x1, y1). Each cell is split along that diagonal.
    pub fn height_at(&self, x: f32, y: f32) -> Option<f32> {
        let u = (x - self.origin_m[0]) / self.resolution_m;
        let v = (y - self.origin_m[1]) / self.resolution_m;
        if !(0.0..=(self.nx - 1) as f32).contains(&u) || !(0.0..=(self.ny - 1) as f32).contains(&v)
        {
            return None;
        }
        let ix = (u.floor() as usize).min(self.nx - 2);
        let iy = (v.floor() as usize).min(self.ny - 2);
        let (fu, fv) = (u - ix as f32, v - iy as f32);
        let (h00, h10, h01, h11) = (
            self.h(ix, iy),
            self.h(ix + 1, iy),
            self.h(ix, iy + 1),
            self.h(ix + 1, iy + 1),
        );
        // Diagonal (0,0)-(1,1): below it (fu >= fv) the triangle (00, 10, 11), above (00, 11, 01).
        Some(if fu >= fv {
            h00 + fu * (h10 - h00) + fv * (h11 - h10)
        } else {
            h00 + fv * (h01 - h00) + fu * (h11 - h01)
        })
    }
}
