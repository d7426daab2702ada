//! The boundary's own tests: a panicking block, NULL and stale components,
//! a wrong GUID or interface, and the resource locations masters send.

use std::ffi::CString;

use super::boundary::{ERROR, FATAL, OK};
use super::common::{percent_decode, resource_dir};
use super::*;
use crate::block::{Block, DefaultExperiment, Documentation, Resources};
use crate::component::{BlockEntry, entry};
use crate::error::BlockError;
use crate::fmi2::*;

crate::block_variables! {
    /// Panics when its input exceeds 1: stands in for a block with a bug.
    pub struct Faulty {
        /// Input
        #[input(name = "u", unit = "1")]
        u: f64 = 0.0,
        /// Output
        #[output(name = "y", unit = "1")]
        #[depends(u)]
        y: f64 = 0.0,
    }
}

impl Block for Faulty {
    const IDENTIFIER: &'static str = "Faulty";
    const DESCRIPTION: &'static str = "test block";
    const DOCUMENTATION: Documentation =
        Documentation { impact_name: "-", purpose: "-", equations: &[], default_data: "-", limitations: "-" };
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1 };
    type Tables = ();
    fn load_tables(&self, _: &Resources<'_>) -> Result<(), BlockError> {
        Ok(())
    }
    fn outputs(&mut self, _: f64, _: &()) {
        assert!(self.u <= 1.0, "u = {} is more than this test block can take", self.u);
        self.y = self.u;
    }
}

const BLOCKS: &[BlockEntry] = &[entry::<Faulty>()];

fn instantiate_faulty() -> fmi2Component {
    let guid = CString::new(crate::model_info::guid::<Faulty>().unwrap()).unwrap();
    let dir = CString::new(format!("file://{}", std::env::temp_dir().display())).unwrap();
    // SAFETY: every pointer is a valid NUL-terminated string or NULL,
    // as fmi2Instantiate expects.
    unsafe {
        instantiate(
            BLOCKS,
            c"t".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            dir.as_ptr(),
            std::ptr::null(),
            0,
            0,
        )
    }
}

#[test]
fn a_panic_in_a_block_becomes_fatal_and_only_free_remains() {
    let c = instantiate_faulty();
    assert!(!c.is_null());
    // SAFETY: `c` is a live component from instantiate_faulty; the
    // arrays hold one element each.
    unsafe {
        assert_eq!(setup_experiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(enter_initialization_mode(c), OK);
        assert_eq!(exit_initialization_mode(c), OK);
        assert_eq!(set_real(c, &0, 1, &2.0), OK);
        let mut y = 0.0;
        assert_eq!(get_real(c, &1, 1, &mut y), FATAL);
        assert_eq!(do_step(c, 0.0, 0.1, 0), ERROR);
        assert_eq!(reset(c), ERROR);
        free_instance(c);
    }
}

#[test]
fn null_and_stale_components_are_refused() {
    // SAFETY: NULL is allowed by `component`'s contract.
    unsafe {
        assert_eq!(do_step(std::ptr::null_mut(), 0.0, 0.1, 0), ERROR);
        free_instance(std::ptr::null_mut());
    }
    let c = instantiate_faulty();
    // SAFETY: `c` is live; null arrays with n > 0 must be refused.
    unsafe {
        assert_eq!(get_real(c, std::ptr::null(), 1, std::ptr::null_mut()), ERROR);
        free_instance(c);
    }
}

#[test]
fn a_wrong_guid_or_type_instantiates_nothing() {
    let dir = CString::new(format!("file://{}", std::env::temp_dir().display())).unwrap();
    // SAFETY: valid strings and a NULL callbacks pointer, which
    // fmi2Instantiate accepts (no logger).
    unsafe {
        let c = instantiate(
            BLOCKS,
            c"t".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            c"{nope}".as_ptr(),
            dir.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
        let guid = CString::new(crate::model_info::guid::<Faulty>().unwrap()).unwrap();
        let c = instantiate(BLOCKS, c"t".as_ptr(), 7, guid.as_ptr(), dir.as_ptr(), std::ptr::null(), 0, 0);
        assert!(c.is_null());
        // Both interfaces of the same binary.
        let c = instantiate(
            BLOCKS,
            c"t".as_ptr(),
            fmi2Type_fmi2ModelExchange,
            guid.as_ptr(),
            dir.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(do_step(c, 0.0, 0.1, 0), ERROR);
        free_instance(c);
    }
}

#[test]
fn resource_locations_in_the_forms_masters_send() {
    let dir = std::env::temp_dir();
    let d = dir.to_str().unwrap();
    assert_eq!(resource_dir(&format!("file://{d}")).unwrap(), dir);
    assert_eq!(resource_dir(&format!("file:{d}")).unwrap(), dir);
    assert_eq!(resource_dir(&format!("file://localhost{d}")).unwrap(), dir);
    assert!(resource_dir("file:///no/such/dir").unwrap_err().contains("cannot be read"));
    assert!(resource_dir("http://example.org/x").unwrap_err().contains("not a file: URI"));
    assert_eq!(percent_decode("/a%20b").unwrap(), "/a b");
    assert!(percent_decode("/a%2").is_err());
}
