//! Arbitrary UTF-8 through `toml` into every configuration type (TOML can
//! spell `nan` and `inf`); a configuration that parses must build or be
//! refused without panicking, and one that builds runs a fixed sequence
//! under the promise checks.
#![no_main]

use adrc::{PiConfig, VelocityConfig};
use adrc_fuzz::{fixed_sequence, Num};
use libfuzzer_sys::fuzz_target;
use serde::de::DeserializeOwned;

fn load<T: Num, C>(text: &str)
where
    VelocityConfig<T, C>: DeserializeOwned,
    C: adrc::ChannelConfig<T> + core::fmt::Debug,
    C::Channel: adrc_fuzz::Law<T>,
{
    if let Ok(config) = toml::from_str::<VelocityConfig<T, C>>(text) {
        fixed_sequence(&config);
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = core::str::from_utf8(data) else {
        return;
    };
    load::<f64, adrc::AdrcConfig<f64>>(text);
    load::<f64, PiConfig<f64>>(text);
    load::<f32, adrc::AdrcConfig<f32>>(text);
    load::<f32, PiConfig<f32>>(text);
});
