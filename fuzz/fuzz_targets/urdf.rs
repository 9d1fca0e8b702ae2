//! The URDF loader on any text.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(chain) = kinematics::SerialChain::from_urdf(text, None, None) {
        let _ = chain.fk(&vec![0.0; chain.dof()]);
    }
});
