//! The guarantees of a configuration in words, shared by `tune` and
//! `check` so that both say the same thing of the same certificate.

use adrc::{DisturbanceClass, InertiaRange, Load, TrackCompatibility, TrackMixer, VelocityConfig};

/// Units of one channel.
pub struct Units {
    pub name: &'static str,
    pub velocity: &'static str,
    pub input: &'static str,
    pub inertia: &'static str,
    pub error: &'static str,
}

pub const ANGULAR: Units = Units {
    name: "angular",
    velocity: "rad/s",
    input: "N·m",
    inertia: "kg·m²",
    error: "yaw-rate error",
};

pub const LINEAR: Units = Units {
    name: "linear",
    velocity: "m/s",
    input: "N",
    inertia: "kg",
    error: "speed error",
};

fn class(c: &DisturbanceClass<f64>, u: &Units) -> String {
    match *c {
        DisturbanceClass::BoundedRate { rate } => {
            format!("changing by at most {rate} {}/s", u.input)
        }
        DisturbanceClass::BoundedVariation { variation } => {
            format!("varying by at most {variation} {} in all", u.input)
        }
        DisturbanceClass::RateAndJumps { rate, jump, dwell } => format!(
            "jumps of up to {jump} {} at least {dwell} s apart, drifting by {rate} {}/s",
            u.input, u.input
        ),
    }
}

fn range(r: Option<&InertiaRange<f64>>, nominal: f64, u: &Units) -> String {
    match r {
        None => format!("the controller's own {nominal} {}", u.inertia),
        Some(r) if r.min == r.max => format!("{} {}", r.min, u.inertia),
        Some(r) if r.pieces == 1 => format!(
            "every {} from {} to {} {} (changing at any rate)",
            if u.name == "linear" {
                "mass"
            } else {
                "yaw inertia"
            },
            r.min,
            r.max,
            u.inertia
        ),
        Some(r) => format!(
            "every {} from {} to {} {} (constant during a run)",
            if u.name == "linear" {
                "mass"
            } else {
                "yaw inertia"
            },
            r.min,
            r.max,
            u.inertia
        ),
    }
}

fn load(l: &Load<f64>, u: &Units) -> String {
    let bound = match l.disturbance_bound {
        Some(b) => format!("never beyond {b} {}", u.input),
        None => "unbounded".to_string(),
    };
    format!(
        "  {}: disturbances of {}, {bound}; noise within {} {}, initial error up to {} {}",
        u.name,
        class(&l.class, u),
        l.measurement_noise,
        u.velocity,
        l.initial_error,
        u.velocity
    )
}

/// What `certificate` (of `config` with these loads) guarantees, in words.
/// `None`-able figures read as "no bound" rather than a number.
pub fn guarantee(
    config: &VelocityConfig<f64>,
    angular: &Load<f64>,
    linear: &Load<f64>,
    c: &TrackCompatibility<f64>,
) -> String {
    let mut s = String::new();
    let tau = TrackMixer::new(&config.mixer)
        .map(|m| m.motor_limit())
        .unwrap_or(config.mixer.torque_limit);
    s += &format!(
        "For {} and {},\n",
        range(linear.inertia.as_ref(), config.linear.inertia, &LINEAR),
        range(angular.inertia.as_ref(), config.angular.inertia, &ANGULAR)
    );
    s += "every disturbance of these classes, sensor errors within their bounds and the initial\n";
    s += &format!("errors below, sampled at {} s:\n", config.period);
    s += &load(angular, &ANGULAR);
    s.push('\n');
    s += &load(linear, &LINEAR);
    s.push('\n');
    let worst = c
        .worst_track_torque
        .map_or("an unbounded torque".to_string(), |w| format!("{w:.2}"));
    if c.compatible {
        s += &format!(
            "  - no track ever asks for more than {worst} of its {tau} N·m: the motors never saturate;\n"
        );
        s += &format!(
            "  - the {} stays within {:.4} {}, the {} within {:.4} {};\n",
            ANGULAR.error,
            c.angular.peak_error,
            ANGULAR.velocity,
            LINEAR.error,
            c.linear.peak_error,
            LINEAR.velocity
        );
        let track = c.linear.peak_error + 0.5 * config.mixer.track_spacing * c.angular.peak_error;
        s += &format!("  - each track's speed error within {track:.4} m/s.\n");
        if let Some(k) = c.max_initial_error_scale {
            s += &format!(
                "The initial errors may be {k:.2} times larger with the verdict unchanged.\n"
            );
        }
    } else {
        s += &format!(
            "  - NOT certified: a track may ask for {worst} of its {tau} N·m, so the motors may saturate\n"
        );
        for (u, ch, limit) in [
            (&ANGULAR, &c.angular, "τ̄max"),
            (&LINEAR, &c.linear, "F_max"),
        ] {
            let verdict = if ch.compatible { "within" } else { "beyond" };
            s += &match (ch.worst_input, ch.margin) {
                (Some(w), Some(m)) => format!(
                    "    {}: the worst input {w:.4} {}, {verdict} its {limit} = {:.2} {};\n",
                    u.name,
                    u.input,
                    w + m,
                    u.input
                ),
                _ => format!("    {}: the input is unbounded;\n", u.name),
            };
        }
        s += "    no bound on the errors follows.\n";
    }
    s
}
