//! A borrowed 2-D view of a row-major raster.

use thiserror::Error;

/// A raster whose buffer does not match its size.
#[derive(Debug, Clone, Copy, Error, PartialEq, Eq)]
#[error("raster of {len} values is not {width}×{height}")]
pub struct GridError {
    /// Values in the buffer.
    pub len: usize,
    /// Width asked for.
    pub width: usize,
    /// Height asked for.
    pub height: usize,
}

fn check(len: usize, width: usize, height: usize) -> Result<(), GridError> {
    if width.checked_mul(height) == Some(len) {
        Ok(())
    } else {
        Err(GridError { len, width, height })
    }
}

/// A borrowed row-major `width × height` raster: pixel `(x, y)` is `data[y · width + x]`.
/// Made only by [`Grid::new`], which checks the buffer's length, so every accessor may index
/// without checking the size again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid<'a, T> {
    data: &'a [T],
    width: usize,
    height: usize,
}

impl<'a, T> Grid<'a, T> {
    /// A view of `data` as `width × height`.
    ///
    /// # Errors
    /// [`GridError`] when `data.len() != width · height`.
    pub fn new(data: &'a [T], width: usize, height: usize) -> Result<Self, GridError> {
        check(data.len(), width, height)?;
        Ok(Grid {
            data,
            width,
            height,
        })
    }

    /// Columns.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Number of pixels, `width · height`.
    #[must_use]
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether the raster has no pixel.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The whole buffer, row-major.
    #[must_use]
    pub fn as_slice(&self) -> &'a [T] {
        self.data
    }

    /// Pixel `(x, y)`, or `None` outside the raster.
    #[must_use]
    pub fn get(&self, x: usize, y: usize) -> Option<&'a T> {
        (x < self.width && y < self.height).then(|| &self.data[y * self.width + x])
    }

    /// Row `y`.
    ///
    /// # Panics
    /// When `y >= height`.
    #[must_use]
    pub fn row(&self, y: usize) -> &'a [T] {
        assert!(
            y < self.height,
            "row {y} of a raster of {} rows",
            self.height
        );
        &self.data[y * self.width..(y + 1) * self.width]
    }

    /// The rows, top to bottom.
    pub fn rows(&self) -> impl Iterator<Item = &'a [T]> + 'a {
        let (data, w) = (self.data, self.width);
        (0..self.height).map(move |y| &data[y * w..(y + 1) * w])
    }
}

/// A mutably borrowed row-major `width × height` raster (see [`Grid`]).
#[derive(Debug, PartialEq)]
pub struct GridMut<'a, T> {
    data: &'a mut [T],
    width: usize,
    height: usize,
}

impl<'a, T> GridMut<'a, T> {
    /// A mutable view of `data` as `width × height`.
    ///
    /// # Errors
    /// [`GridError`] when `data.len() != width · height`.
    pub fn new(data: &'a mut [T], width: usize, height: usize) -> Result<Self, GridError> {
        check(data.len(), width, height)?;
        Ok(GridMut {
            data,
            width,
            height,
        })
    }

    /// Columns.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// A shared view of the same raster.
    #[must_use]
    pub fn as_grid(&self) -> Grid<'_, T> {
        Grid {
            data: self.data,
            width: self.width,
            height: self.height,
        }
    }

    /// The whole buffer, row-major.
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        self.data
    }

    /// Pixel `(x, y)`, or `None` outside the raster.
    pub fn get_mut(&mut self, x: usize, y: usize) -> Option<&mut T> {
        (x < self.width && y < self.height).then(|| &mut self.data[y * self.width + x])
    }

    /// Row `y`.
    ///
    /// # Panics
    /// When `y >= height`.
    pub fn row_mut(&mut self, y: usize) -> &mut [T] {
        assert!(
            y < self.height,
            "row {y} of a raster of {} rows",
            self.height
        );
        &mut self.data[y * self.width..(y + 1) * self.width]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn construction_is_checked_and_access_is_row_major() {
        let v: Vec<u8> = (0..6).collect();
        assert_eq!(
            Grid::new(&v, 4, 2),
            Err(GridError {
                len: 6,
                width: 4,
                height: 2
            })
        );
        assert!(Grid::new(&v, usize::MAX, 2).is_err());
        let g = Grid::new(&v, 3, 2).unwrap();
        assert_eq!((g.width(), g.height(), g.len()), (3, 2, 6));
        assert_eq!(g.get(2, 1), Some(&5));
        assert_eq!(g.get(3, 0), None);
        assert_eq!(g.get(0, 2), None);
        assert_eq!(g.row(1), &[3, 4, 5]);
        assert_eq!(g.rows().collect::<Vec<_>>(), [&[0, 1, 2][..], &[3, 4, 5]]);
        let e: [u8; 0] = [];
        assert_eq!(Grid::new(&e, 0, 5).unwrap().rows().count(), 5);
        let mut m = v.clone();
        let mut gm = GridMut::new(&mut m, 2, 3).unwrap();
        *gm.get_mut(1, 2).unwrap() = 9;
        gm.row_mut(0)[0] = 7;
        assert_eq!(gm.as_grid().row(2), &[4, 9]);
        assert!(gm.get_mut(2, 0).is_none());
        assert_eq!(m, [7, 1, 2, 3, 4, 9]);
        assert!(GridMut::new(&mut m, 5, 1).is_err());
    }
}
