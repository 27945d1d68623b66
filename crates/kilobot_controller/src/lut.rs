//! The look-up-table genotype and the controller that drives with it.

use crate::{Controller, MotorCommand, Sensors, SituationIndex};

/// Rows of the look-up table (paper Table 1).
pub const LUT_ROWS: usize = 10;
/// Genes of one genotype: a (left, right) pair per row, stored row by row as
/// `[l1, r1, l2, r2, ..., l10, r10]`.
pub const GENOME_LEN: usize = 2 * LUT_ROWS;

/// Why a gene vector is not a valid LUT.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LutError {
    #[error("a LUT needs exactly {GENOME_LEN} genes (10 rows of left, right), got {0}")]
    WrongLength(usize),
    #[error("gene {index} is {value}; every motor speed must be a number in [0, 1]")]
    OutOfRange { index: usize, value: f64 },
}

/// A validated look-up table: 10 rows of (left, right) motor speeds in `[0, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Lut {
    genes: [f64; GENOME_LEN],
}

impl Lut {
    /// Builds a LUT from a gene vector, rejecting a wrong length, NaN or a value outside `[0, 1]`.
    pub fn from_genes(genes: &[f64]) -> Result<Lut, LutError> {
        if genes.len() != GENOME_LEN {
            return Err(LutError::WrongLength(genes.len()));
        }
        if let Some((index, &value)) = genes.iter().enumerate().find(|(_, g)| !(0.0..=1.0).contains(*g)) {
            return Err(LutError::OutOfRange { index, value });
        }
        let mut lut = Lut { genes: [0.0; GENOME_LEN] };
        lut.genes.copy_from_slice(genes);
        Ok(lut)
    }

    /// The motor command stored in 1-based `row`.
    #[inline]
    pub fn row(&self, row: usize) -> MotorCommand {
        let i = 2 * (row - 1);
        MotorCommand { left: self.genes[i], right: self.genes[i + 1] }
    }

    pub fn genes(&self) -> &[f64; GENOME_LEN] {
        &self.genes
    }
}

/// The paper's controller: compute the situation row, drive with that row of the LUT.
#[derive(Clone, Debug)]
pub struct LutController {
    pub lut: Lut,
    pub index: SituationIndex,
}

impl LutController {
    pub fn new(lut: Lut, index: SituationIndex) -> Self {
        LutController { lut, index }
    }
}

impl Controller for LutController {
    #[inline]
    fn step(&mut self, sensors: &Sensors) -> MotorCommand {
        self.lut.row(self.index.row(sensors))
    }

    #[inline]
    fn as_lut(&self) -> Option<&LutController> {
        Some(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DistanceAggregate, LightTerm, Task};

    #[test]
    fn genes_are_row_major_left_then_right() {
        let genes: Vec<f64> = (0..GENOME_LEN).map(|g| g as f64 / 100.0).collect();
        let lut = Lut::from_genes(&genes).unwrap();
        assert_eq!(lut.row(1), MotorCommand { left: 0.0, right: 0.01 });
        assert_eq!(lut.row(10), MotorCommand { left: 0.18, right: 0.19 });
    }

    #[test]
    fn bad_gene_vectors_are_errors_not_panics() {
        assert_eq!(Lut::from_genes(&[0.5; 19]), Err(LutError::WrongLength(19)));
        let mut g = vec![0.5; GENOME_LEN];
        g[7] = f64::NAN;
        assert!(matches!(Lut::from_genes(&g), Err(LutError::OutOfRange { index: 7, .. })));
        g[7] = 1.5;
        assert!(matches!(Lut::from_genes(&g), Err(LutError::OutOfRange { index: 7, .. })));
    }

    #[test]
    fn controller_drives_with_the_row_of_its_situation() {
        let genes: Vec<f64> = (0..GENOME_LEN).map(|g| g as f64 / 100.0).collect();
        let index = SituationIndex {
            task: Task::Positive,
            light: LightTerm::Normalised,
            distance: DistanceAggregate::Sum,
            range_mm: 100.0,
            alone: crate::Alone::Worst,
            negative_light: crate::NegativeLight::Inverse,
            lowest_value: 0.0,
        };
        let mut c = LutController::new(Lut::from_genes(&genes).unwrap(), index);
        // row 2 (see index tests): genes 2 and 3
        assert_eq!(c.step(&Sensors::new(0.8, &[30.0, 40.0])), MotorCommand { left: 0.02, right: 0.03 });
    }
}
