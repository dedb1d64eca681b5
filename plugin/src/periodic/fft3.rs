//! Unnormalised three-dimensional real-to-complex FFT on a row-major `M0 x M1 x M2` grid:
//! real FFTs along the last (contiguous) axis, keeping `M2/2 + 1` frequencies
//! (realfft), then complex FFTs along the other two (rustfft). The inverse undoes it
//! times `M0 M1 M2`.

use rayon::prelude::*;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Plans for one grid shape.
pub struct Fft3 {
    dims: [usize; 3],
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    forward: [Arc<dyn Fft<f64>>; 2],
    inverse: [Arc<dyn Fft<f64>>; 2],
}

impl Fft3 {
    /// Plans for a grid of `dims` points.
    pub fn new(dims: [usize; 3]) -> Self {
        let mut real = RealFftPlanner::<f64>::new();
        let mut complex = FftPlanner::<f64>::new();
        Self {
            dims,
            r2c: real.plan_fft_forward(dims[2]),
            c2r: real.plan_fft_inverse(dims[2]),
            forward: [
                complex.plan_fft_forward(dims[0]),
                complex.plan_fft_forward(dims[1]),
            ],
            inverse: [
                complex.plan_fft_inverse(dims[0]),
                complex.plan_fft_inverse(dims[1]),
            ],
        }
    }

    /// Number of complex values of a transformed grid, `M0 M1 (M2/2 + 1)`.
    pub fn complex_len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.half()
    }

    /// `M2/2 + 1`.
    pub fn half(&self) -> usize {
        self.dims[2] / 2 + 1
    }

    /// Forward transform of `real` (overwritten as scratch) into `spectrum`.
    pub fn forward(&self, real: &mut [f64], spectrum: &mut [Complex<f64>]) {
        let [_, _, m2] = self.dims;
        let h = self.half();
        real.par_chunks_mut(m2)
            .zip(spectrum.par_chunks_mut(h))
            .for_each(|(row, out)| {
                self.r2c
                    .process(row, out)
                    .expect("row lengths match the plan");
            });
        self.along_axis1(spectrum, &self.forward[1]);
        self.along_axis0(spectrum, &self.forward[0]);
    }

    /// Inverse transform of `spectrum` (overwritten as scratch) into `real`, times
    /// `M0 M1 M2`.
    pub fn inverse(&self, spectrum: &mut [Complex<f64>], real: &mut [f64]) {
        let [_, _, m2] = self.dims;
        let h = self.half();
        self.along_axis0(spectrum, &self.inverse[0]);
        self.along_axis1(spectrum, &self.inverse[1]);
        spectrum
            .par_chunks_mut(h)
            .zip(real.par_chunks_mut(m2))
            .for_each(|(row, out)| {
                // The zero (and, for even M2, Nyquist) frequency of a real signal is real;
                // rounding of the other passes leaves a trace that is dropped here.
                row[0].im = 0.0;
                if m2 % 2 == 0 {
                    row[h - 1].im = 0.0;
                }
                self.c2r
                    .process(row, out)
                    .expect("row lengths and real end points match the plan");
            });
    }

    fn along_axis1(&self, spectrum: &mut [Complex<f64>], fft: &Arc<dyn Fft<f64>>) {
        let [_, m1, _] = self.dims;
        let h = self.half();
        spectrum.par_chunks_mut(m1 * h).for_each(|slab| {
            let mut buffers = LineBuffers::new(m1, fft.as_ref());
            for k in 0..h {
                buffers.transform(slab, k, h, fft.as_ref());
            }
        });
    }

    fn along_axis0(&self, spectrum: &mut [Complex<f64>], fft: &Arc<dyn Fft<f64>>) {
        let [m0, m1, _] = self.dims;
        let stride = m1 * self.half();
        let mut buffers = LineBuffers::new(m0, fft.as_ref());
        for c in 0..stride {
            buffers.transform(spectrum, c, stride, fft.as_ref());
        }
    }
}

/// A gathered line and the FFT's scratch, allocated once per pass.
struct LineBuffers {
    line: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl LineBuffers {
    fn new(len: usize, fft: &dyn Fft<f64>) -> Self {
        let zero = Complex::new(0.0, 0.0);
        Self {
            line: vec![zero; len],
            scratch: vec![zero; fft.get_inplace_scratch_len()],
        }
    }

    /// Transforms the strided line `data[start + i stride]`, `i < len`, in place.
    fn transform(
        &mut self,
        data: &mut [Complex<f64>],
        start: usize,
        stride: usize,
        fft: &dyn Fft<f64>,
    ) {
        for (i, v) in self.line.iter_mut().enumerate() {
            *v = data[start + i * stride];
        }
        fft.process_with_scratch(&mut self.line, &mut self.scratch);
        for (i, v) in self.line.iter().enumerate() {
            data[start + i * stride] = *v;
        }
    }
}
