//! Reading LUTs from files for `kilobots evaluate`: one LUT (`rows:` of 10
//! `[left, right]` pairs, `genes:` of 20 numbers, or a bare list of 20
//! numbers), or a population file written by `evolve` (`populations/*.json`).
//! YAML or JSON.

use kilobot_controller::{GENOME_LEN, LUT_ROWS, Lut, LutError};
use serde::Deserialize;

/// Why a LUT file could not be used; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum LutFileError {
    #[error("--lut: cannot read {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error(
        "{origin}: not a LUT file: expected `rows:` with {LUT_ROWS} [left, right] pairs, `genes:` with {GENOME_LEN} numbers, a list of {GENOME_LEN} numbers, or a population file from `kilobots evolve`"
    )]
    NotALut { origin: String, source: serde_yaml::Error },
    #[error("{origin}: rows: a LUT has {LUT_ROWS} rows, got {got}")]
    Rows { origin: String, got: usize },
    #[error("{origin}: the population is empty")]
    EmptyPopulation { origin: String },
    #[error("{what}: {source}")]
    Invalid { what: String, source: LutError },
}

/// What a LUT file holds.
#[derive(Clone, Debug, PartialEq)]
pub enum LutSource {
    /// One LUT, for every robot.
    Single(Vec<f64>),
    /// A population: genomes with the fitness they scored.
    Population(Vec<(Vec<f64>, f64)>),
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Raw {
    Rows { rows: Vec<[f64; 2]> },
    Genes { genes: Vec<f64> },
    Population { final_population: Vec<RawIndividual> },
    Bare(Vec<f64>),
}

#[derive(Deserialize)]
struct RawIndividual {
    genes: Vec<f64>,
    fitness: f64,
}

fn check(genes: Vec<f64>, what: &str) -> Result<Vec<f64>, LutFileError> {
    Lut::from_genes(&genes).map_err(|source| LutFileError::Invalid { what: what.to_string(), source })?;
    Ok(genes)
}

/// Parses the text of a LUT file; `origin` names it in errors.
pub fn parse(text: &str, origin: &str) -> Result<LutSource, LutFileError> {
    let raw: Raw =
        serde_yaml::from_str(text).map_err(|source| LutFileError::NotALut { origin: origin.to_string(), source })?;
    match raw {
        Raw::Rows { rows } => {
            if rows.len() != LUT_ROWS {
                return Err(LutFileError::Rows { origin: origin.to_string(), got: rows.len() });
            }
            Ok(LutSource::Single(check(rows.iter().flatten().copied().collect(), origin)?))
        }
        Raw::Genes { genes } | Raw::Bare(genes) => Ok(LutSource::Single(check(genes, origin)?)),
        Raw::Population { final_population } => {
            if final_population.is_empty() {
                return Err(LutFileError::EmptyPopulation { origin: origin.to_string() });
            }
            final_population
                .into_iter()
                .enumerate()
                .map(|(i, ind)| Ok((check(ind.genes, &format!("{origin}: individual {i}"))?, ind.fitness)))
                .collect::<Result<_, LutFileError>>()
                .map(LutSource::Population)
        }
    }
}

/// The hand-made positive-phototaxis LUT of MODEL.md §10 (rows 1-5 stop, rows
/// 6-10 drive in wide arcs), as shipped in `examples/luts/`.
pub fn hand_made_phototaxis() -> Vec<f64> {
    match parse(include_str!("../../../examples/luts/hand_made_phototaxis.yaml"), "hand_made_phototaxis.yaml") {
        Ok(LutSource::Single(genes)) => genes,
        other => unreachable!("the shipped file holds one valid LUT, not {other:?}"),
    }
}

/// Reads and parses a LUT file.
pub fn read(path: &str) -> Result<LutSource, LutFileError> {
    let failed = |source| LutFileError::Read { path: path.to_string(), source };
    let text = if path.ends_with(".zst") {
        // A population a study commits compressed (populations/*.json.zst).
        let bytes = zstd::decode_all(std::fs::File::open(path).map_err(failed)?).map_err(failed)?;
        String::from_utf8(bytes)
            .map_err(|e| failed(std::io::Error::new(std::io::ErrorKind::InvalidData, e.utf8_error())))?
    } else {
        std::fs::read_to_string(path).map_err(failed)?
    };
    parse(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_form_parses_and_bad_ones_say_why() {
        let shipped = include_str!("../../../examples/luts/hand_made_phototaxis.yaml");
        let LutSource::Single(g) = parse(shipped, "shipped").unwrap() else { panic!("one LUT") };
        assert_eq!(&g[8..12], &[0.0, 0.0, 1.0, 0.9]);
        assert_eq!(parse("genes: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]", "x").unwrap(), LutSource::Single(vec![0.5; 20]));
        assert_eq!(parse(&format!("{:?}", vec![0.25; 20]), "x").unwrap(), LutSource::Single(vec![0.25; 20]));
        let pop = r#"{"final_population": [{"genes": [0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1], "fitness": 3.0}]}"#;
        assert_eq!(parse(pop, "x").unwrap(), LutSource::Population(vec![(vec![0.1; 20], 3.0)]));
        assert!(parse("rows: [[0, 0]]", "f").unwrap_err().to_string().contains("a LUT has 10 rows, got 1"));
        assert!(
            parse(&format!("{:?}", vec![1.5; 20]), "f").unwrap_err().to_string().contains("must be a number in [0, 1]")
        );
        assert!(parse("hello: 1", "f").unwrap_err().to_string().contains("not a LUT file"));
    }

    #[test]
    fn a_compressed_population_reads_as_the_plain_one() {
        let dir = tempfile::tempdir().unwrap();
        let pop = r#"{"final_population": [{"genes": [0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1], "fitness": 3.0}]}"#;
        let (plain, packed) = (dir.path().join("p.json"), dir.path().join("p.json.zst"));
        std::fs::write(&plain, pop).unwrap();
        std::fs::write(&packed, zstd::encode_all(pop.as_bytes(), 3).unwrap()).unwrap();
        assert_eq!(read(plain.to_str().unwrap()).unwrap(), read(packed.to_str().unwrap()).unwrap());
        std::fs::write(&packed, b"not zstd").unwrap();
        assert!(read(packed.to_str().unwrap()).unwrap_err().to_string().contains("p.json.zst"));
    }
}
