//! The `adrc` velocity controller in firmware, to copy into your own:
//! RTIC 2 on an STM32F411, a timer interrupt at the controller's period,
//! logs over `defmt-rtt`.
//!
//! Every period the timer's interrupt reads the two sprocket speeds and the
//! gyro, steps the controller, writes the two track torques and logs. The
//! reads and writes are stubs: put your drivers where the comments say.
//!
//! `cargo run --release` flashes a board through a debug probe and prints
//! the logs (`probe-rs`, see `.cargo/config.toml`); `cargo build --release`
//! only builds.
#![no_std]
#![no_main]

// the logs go to the debug probe over RTT (no UART needed)
use defmt_rtt as _;
// a panic prints its message over defmt and halts the core
use panic_probe as _;

#[rtic::app(device = stm32f4xx_hal::pac, peripherals = true)]
mod app {
    use adrc::{Velocities, VelocityConfig, VelocityController};
    use cortex_m::peripheral::DWT;
    use stm32f4xx_hal::{
        pac::TIM2,
        prelude::*,
        rcc,
        timer::{CounterUs, Event, Flag},
    };

    /// What the robot is asked to do until your planner or remote control
    /// says otherwise: 0.3 m/s straight ahead.
    const CRUISE: Velocities<f32> = Velocities {
        linear: 0.3,
        angular: 0.0,
    };

    /// Log the whole output once every this many samples (1 s at 100 Hz).
    /// Every sample would be over 10 kB/s through a 1 KiB RTT buffer: a
    /// probe that reads late would lose logs (or, with RTT in its blocking
    /// mode, stall this interrupt).
    const LOG_EVERY: u32 = 100;

    #[shared]
    struct Shared {}

    /// State that only the timer's interrupt uses.
    #[local]
    struct Local {
        timer: CounterUs<TIM2>,
        controller: VelocityController<f32>,
        /// Sprocket radius `d/2` (m), to turn sprocket speeds into `v`.
        sprocket_radius: f32,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        let dp = cx.device;
        // the cycle counter times each step (see `tick`)
        let mut core = cx.core;
        core.DCB.enable_trace();
        core.DWT.enable_cycle_counter();
        // 84 MHz from the internal oscillator; a board with a crystal would
        // use `rcc::Config::hse(..)`
        let mut rcc = dp.RCC.freeze(rcc::Config::hsi().sysclk(84.MHz()));

        // The paper's robot and tuning (T = 0.01 s). For your robot, fill in
        // a `VelocityConfig` with its inertias, geometry and gains
        // (docs/configuration.md; `adrc tune` finds the gains). It is
        // checked here, once: a bad one stops the firmware with the
        // parameter and the reason in the log.
        let config = VelocityConfig::<f32>::paper_experiment();
        let controller = defmt::unwrap!(VelocityController::new(&config));

        // the timer interrupts once per controller period, in µs
        let period_us = (config.period * 1.0e6 + 0.5) as u32;
        let mut timer = dp.TIM2.counter_us(&mut rcc);
        defmt::unwrap!(timer.start(period_us.micros()));
        timer.listen(Event::Update);

        defmt::info!("controller ready, period {} µs", period_us);
        (
            Shared {},
            Local {
                timer,
                controller,
                sprocket_radius: 0.5 * config.mixer.sprocket_diameter,
            },
        )
    }

    /// One controller period. `step` never allocates, panics or blocks; the
    /// cycles it took are logged with the output, to compare with the
    /// period (840 000 cycles at 84 MHz and 100 Hz).
    #[task(binds = TIM2, local = [timer, controller, sprocket_radius, sample: u32 = 0, stopped: bool = false])]
    fn tick(cx: tick::Context) {
        let tick::LocalResources {
            timer,
            controller,
            sprocket_radius,
            sample,
            stopped,
            ..
        } = cx.local;
        timer.clear_flags(Flag::Update);

        // 1. Measure. The linear velocity is the mean of the two tracks'
        // speeds; the angular one comes from the gyro, since tracks slip
        // when the robot turns. A read that failed may return NaN: the
        // controller holds its output for that sample and flags it.
        let (left, right) = read_sprocket_speeds();
        let measured = Velocities {
            linear: *sprocket_radius * 0.5 * (left + right),
            angular: read_gyro_yaw_rate(),
        };

        // 2. Control. After a safe stop the robot is held at standstill
        // until someone restarts it (here: a reset of the board), even if
        // the failed sensor comes back.
        let reference = if *stopped {
            Velocities::default()
        } else {
            CRUISE
        };
        let start = DWT::cycle_count();
        let out = controller.step(reference, measured);
        let cycles = DWT::cycle_count().wrapping_sub(start);

        // 3. Act. During a safe stop these torques are the controller's
        // braking ones (the failed channel's input going to zero, the other
        // holding the robot still): keep sending them.
        write_track_torques(out.tracks.left, out.tracks.right);

        // 4. Tell.
        if out.safe_stop() && !*stopped {
            *stopped = true;
            defmt::error!(
                "safe stop at sample {}: {}, angular faults {}, linear faults {}",
                *sample,
                out.conditioning,
                out.angular.faults,
                out.linear.faults
            );
        } else if out.faulted() {
            defmt::warn!(
                "sample {}: angular faults {}, linear faults {}",
                *sample,
                out.angular.faults,
                out.linear.faults
            );
        }
        if *sample % LOG_EVERY == 0 {
            defmt::info!("sample {} ({} cycles): {}", *sample, cycles, out);
        }
        *sample = sample.wrapping_add(1);
    }

    /// Left and right sprocket speeds (rad/s, positive driving forward).
    ///
    /// Your encoder driver goes here: e.g. a timer in encoder mode per
    /// track (`stm32f4xx_hal::qei`), counts per period times `2π / (counts
    /// per revolution · T)`. Hold the drivers in [`Local`] and pass them in.
    fn read_sprocket_speeds() -> (f32, f32) {
        (0.0, 0.0)
    }

    /// Yaw rate (rad/s, positive turning left) from your gyro driver (an
    /// IMU on I²C or SPI): in rad/s, not deg/s.
    fn read_gyro_yaw_rate() -> f32 {
        0.0
    }

    /// Left and right track torques (N·m at the sprocket), within the
    /// mixer's `torque_limit`. Your motor driver goes here: e.g. a PWM duty
    /// of `torque / torque_limit`, or a current set point of
    /// `torque / (gear ratio · torque constant)`.
    fn write_track_torques(_left: f32, _right: f32) {}
}
