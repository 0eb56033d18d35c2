//! The data formats a run writes its map, atlas or time series in.

/// A data format of a run's outputs: `map.csv` or `map.h5` (and the atlas's and the
/// dynamics run's files of the same kinds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Format {
    Csv,
    Hdf5,
}

impl Format {
    /// Every format, in the order messages list them.
    pub const ALL: [Format; 2] = [Format::Csv, Format::Hdf5];

    /// The name in study files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Hdf5 => "hdf5",
        }
    }

    /// The format of `name` (as [`Format::name`] writes it), if any.
    pub fn from_name(name: &str) -> Option<Format> {
        Format::ALL.into_iter().find(|f| f.name() == name)
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A format equals its name, so that a list of formats reads as the study wrote it.
impl PartialEq<&str> for Format {
    fn eq(&self, name: &&str) -> bool {
        self.name() == *name
    }
}

/// The names of `formats`, in their order: `["csv", "hdf5"]` in messages (`{:?}`).
pub fn names(formats: &[Format]) -> Vec<&'static str> {
    formats.iter().map(|f| f.name()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_format_reads_back_from_its_name() {
        for format in Format::ALL {
            assert_eq!(Format::from_name(format.name()), Some(format));
            assert_eq!(format.to_string(), format.name());
        }
        assert_eq!(Format::from_name("xlsx"), None);
        assert_eq!(Format::from_name("CSV"), None, "names are lower case");
        assert_eq!(format!("{:?}", names(&Format::ALL)), r#"["csv", "hdf5"]"#);
        assert_eq!(vec![Format::Csv], ["csv"]);
    }

    #[test]
    fn clap_names_are_the_study_names() {
        use clap::ValueEnum;
        for format in Format::ALL {
            let value = format.to_possible_value().unwrap();
            assert_eq!(value.get_name(), format.name());
        }
    }
}
