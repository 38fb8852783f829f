//! The parallel passes give the serial results byte for byte: `simulate`'s closed-loop,
//! open-loop and stability passes on threads against the same passes in turn, and
//! `wmr eval` on a large stream with one thread against several.

mod common;

use std::io::Write;
use std::process::Stdio;

use common::{vehicle, wmr_command};
use wmr::manoeuvre::Manoeuvre;
use wmr::output::{csv, summary};
use wmr::sim::coordinates::CoordinateChoice;
use wmr::sim::{simulate, Options, Simulation};

/// The simulation with its wall times (which no two runs share) set to zero.
fn without_times(mut sim: Simulation) -> Simulation {
    sim.ik_seconds = 0.0;
    sim.closed.seconds = 0.0;
    for run in [sim.open.as_mut(), sim.open_motors.as_mut()]
        .into_iter()
        .flatten()
    {
        run.seconds = 0.0;
    }
    sim.stability_seconds = 0.0;
    if let Some(contact) = sim.contact.as_mut() {
        contact.seconds = 0.0;
    }
    sim.options.parallel = false;
    sim
}

#[test]
fn parallel_passes_give_the_serial_simulation() {
    for (name, coordinates) in [
        ("paper", CoordinateChoice::Joints),
        ("paper", CoordinateChoice::Platform),
    ] {
        let v = vehicle(name);
        let model = wmr_generated::model(name).expect("a bundled vehicle");
        let run = |parallel: bool| {
            let opts = Options {
                coordinates,
                parallel,
                ..Options::default()
            };
            let mut phases = Vec::new();
            let sim = simulate(
                model.as_ref(),
                &v,
                &Manoeuvre::paper(),
                &opts,
                &mut |p, _| {
                    if !phases.iter().any(|q| q == p) {
                        phases.push(p.to_string());
                    }
                },
            )
            .unwrap();
            phases.sort();
            (without_times(sim), phases)
        };
        let (serial, serial_phases) = run(false);
        let (parallel, parallel_phases) = run(true);
        // Every number (states, torques, growth rates, halts) is compared exactly: Debug
        // prints each f64 so that it reads back to the same bits, and NaN as NaN.
        assert_eq!(
            format!("{serial:?}"),
            format!("{parallel:?}"),
            "{name} {coordinates:?}"
        );
        assert_eq!(csv(&serial), csv(&parallel));
        let json = |s: &Simulation| serde_json::to_string(&summary(s, "generated")).unwrap();
        assert_eq!(json(&serial), json(&parallel));
        // Every phase still reports its progress, from the calling thread.
        assert_eq!(serial_phases, parallel_phases);
        assert!(serial.closed.halt.is_none() && !serial.stability.is_empty());
    }
}

/// `wmr eval <args>` on `input`: standard output as bytes.
fn eval(args: &[&str], input: &str) -> Vec<u8> {
    let mut child = wmr_command()
        .arg("eval")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("run wmr");
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_string();
    // Written from a thread: the output pipe fills while the input is still being written.
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().expect("wait for wmr");
    writer.join().unwrap().expect("write stdin");
    assert!(out.status.success());
    out.stdout
}

#[test]
fn eval_on_several_threads_writes_the_serial_stream() {
    // 3,000 lines: states over the whole circle, with bad lines (blank, not JSON, a
    // wrong length, a singular-prone angle set) among them.
    let mut input = String::new();
    for k in 0..3000 {
        let a = k as f64 * 0.001_234_5;
        match k % 97 {
            13 => input.push('\n'),
            29 => input.push_str("{\"psi\": [1, 2]}\n"),
            51 => input.push_str("not json\n"),
            _ => input.push_str(&format!(
                "{{\"psi\": [{}, {}, {}, {}], \"rates\": [{}, {}, {}]}}\n",
                a.sin() * 3.0,
                a * 7.0 % 3.0,
                -a,
                (a * 3.0).cos(),
                a % 2.0 - 1.0,
                0.5,
                -a % 1.5
            )),
        }
    }
    let serial = eval(&["paper", "--threads", "1"], &input);
    assert_eq!(serial.iter().filter(|&&b| b == b'\n').count(), 3000);
    for threads in [
        &["paper", "--threads", "2"][..],
        &["paper", "--threads", "5"],
        &["paper"],
    ] {
        assert!(eval(threads, &input) == serial, "{threads:?}");
    }
    let platform = eval(
        &["paper", "--coordinates", "platform", "--threads", "1"],
        &input,
    );
    assert!(eval(&["paper", "--coordinates", "platform"], &input) == platform);
}
