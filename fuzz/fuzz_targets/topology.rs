//! Arbitrary bytes through the topology loader and, when they load, E and F and the system
//! summary: no input may panic, and every error must name the file.
#![no_main]

use delaycert::spectral::summary::system_summary;
use delaycert::model::topology::{parse, LoadOptions};
use delaycert::model::Formulation;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let options = LoadOptions {
        allow_inconsistent_spacing: data.first().is_some_and(|b| b & 1 == 1),
    };
    match parse("fuzz.json", data, &options) {
        Ok((topology, _)) => {
            for formulation in [Formulation::Reduced, Formulation::Paper] {
                if let Ok(sys) = topology.system(formulation) {
                    let _ = system_summary(&topology, &sys);
                }
            }
        }
        Err(e) => assert!(e.to_string().starts_with("fuzz.json"), "{e}"),
    }
});
