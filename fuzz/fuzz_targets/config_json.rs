//! Arbitrary bytes through `serde_json` into every configuration type; a
//! configuration that parses must build or be refused without panicking,
//! and one that builds runs a fixed sequence under the promise checks and
//! survives a JSON round trip unchanged.
#![no_main]

use adrc::{PiConfig, VelocityConfig};
use adrc_fuzz::{fixed_sequence, Num};
use libfuzzer_sys::fuzz_target;
use serde::{de::DeserializeOwned, Serialize};

fn load<T: Num, C>(data: &[u8])
where
    VelocityConfig<T, C>: DeserializeOwned + Serialize,
    C: adrc::ChannelConfig<T> + PartialEq + core::fmt::Debug,
    C::Channel: adrc_fuzz::Law<T>,
{
    let Ok(config) = serde_json::from_slice::<VelocityConfig<T, C>>(data) else {
        return;
    };
    if adrc::VelocityController::new(&config).is_ok() {
        let text = serde_json::to_string(&config).expect("a valid configuration serializes");
        let back: VelocityConfig<T, C> =
            serde_json::from_str(&text).expect("a serialized configuration loads");
        assert_eq!(
            back, config,
            "JSON round trip changed the configuration: {text}"
        );
    }
    fixed_sequence(&config);
}

fuzz_target!(|data: &[u8]| {
    load::<f64, adrc::AdrcConfig<f64>>(data);
    load::<f64, PiConfig<f64>>(data);
    load::<f32, adrc::AdrcConfig<f32>>(data);
    load::<f32, PiConfig<f32>>(data);
});
