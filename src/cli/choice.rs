//! The command line's names for the library's choices: each a `clap::ValueEnum` mirroring
//! one library enum variant for variant, so that the library derives no command-line trait.

/// A command-line enum mirroring a library enum, with conversions both ways.
macro_rules! mirror {
    ($(#[$meta:meta])* $name:ident => $lib:path { $($(#[$vmeta:meta])* $variant:ident),+ $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
        pub enum $name {
            $($(#[$vmeta])* $variant),+
        }

        impl From<$name> for $lib {
            fn from(choice: $name) -> Self {
                match choice {
                    $($name::$variant => <$lib>::$variant),+
                }
            }
        }

        impl From<$lib> for $name {
            fn from(choice: $lib) -> Self {
                match choice {
                    $(<$lib>::$variant => $name::$variant),+
                }
            }
        }
    };
}

mirror! {
    /// Which implementation of the model evaluates a vehicle.
    Backend => wmr::backend::Backend {
        /// The closed-form code generated at build time from `vehicles/*.toml`.
        Generated,
        /// The numeric reference (nalgebra, LU, dual numbers), from any vehicle file at run time.
        Reference,
    }
}

mirror! {
    /// The integrator of the forward dynamics (33).
    Integrator => wmr::sim::integrate::Integrator {
        /// Adaptive Dormand-Prince 5(4) with dense output.
        Dopri5,
        /// Classical Runge-Kutta 4 with a fixed step.
        Rk4,
    }
}

mirror! {
    /// How a simulation chooses its generalized speeds (docs/model.md §10).
    CoordinateChoice => wmr::sim::coordinates::CoordinateChoice {
        /// Always the joint coordinates.
        Joints,
        /// Always the platform coordinates.
        Platform,
        /// The joint coordinates where J_b stays well conditioned along the whole
        /// inverse-kinematics path, platform coordinates otherwise.
        Auto,
    }
}

mirror! {
    /// Which open loops a simulation runs (docs/model.md §8).
    OpenLoops => wmr::sim::run::OpenLoops {
        /// The generalized forces of the inverse dynamics held as functions of time.
        Generalized,
        /// All 2n motor torques of the split held as functions of time.
        Motors,
        /// Both.
        Both,
    }
}

/// A manoeuvre's ground with `--slope` and `--downhill` (degrees) in place of its own values
/// where given (docs/model.md §19); an error names the option.
pub fn ground(
    slope: Option<f64>,
    downhill: Option<f64>,
    file: &wmr::manoeuvre::Ground,
) -> anyhow::Result<wmr::manoeuvre::Ground> {
    if slope.is_none() && downhill.is_none() {
        return Ok(*file);
    }
    let slope = slope.unwrap_or(file.slope_degrees());
    let downhill = downhill.unwrap_or(file.downhill_degrees());
    wmr::manoeuvre::Ground::from_degrees(slope, downhill).map_err(|e| match e {
        wmr::manoeuvre::ground::GroundError::NonFinite { what, .. } => {
            anyhow::anyhow!("--{what}: {e}")
        }
        _ => anyhow::anyhow!("--slope: {e}"),
    })
}

mirror! {
    /// A model format of another engine (docs/model.md §22).
    ExportFormat => wmr::export::Format {
        /// MuJoCo's MJCF.
        Mjcf,
        /// URDF (a floating base).
        Urdf,
    }
}
