//! Loads an application file and prints its diagnostics: `cargo run --example check FILE`.

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: check FILE");
        std::process::exit(2);
    };
    let path = std::path::Path::new(&path);
    match easyrobots_config::load(path) {
        Ok(l) => {
            let source = std::fs::read_to_string(path).unwrap_or_default();
            for w in &l.warnings {
                println!("{}", w.render(&source, false));
            }
            println!(
                "ok: {} entities, {} sensors, {} strategies, {} controllers, {} warnings",
                l.app.entities.len(),
                l.app.sensors.len(),
                l.app.behaviours.len(),
                l.app.controllers.len(),
                l.warnings.len()
            );
        }
        Err(e) => {
            print!("{}", e.render(false));
            std::process::exit(1);
        }
    }
}
