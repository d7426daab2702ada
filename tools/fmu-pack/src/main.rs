//! The `fmu-pack` command line. See `fmu-pack help`.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use fmu_pack::cargo_build::{self, Profile};
use fmu_pack::libraries::{LIBRARIES, Library, PackagedBlock, all_blocks, select};
use fmu_pack::{MODEL_DESCRIPTIONS_DIR, doc, fmu, show, xml};
use fmu_runtime::variables::Causality;

const USAGE: &str = "\
fmu-pack: packages the IMPACT blocks as FMI 2.0 FMUs (Co-Simulation and Model Exchange)

usage:
  fmu-pack build [--release|--debug] [--out DIR] [NAMES...]
      build the libraries' cdylibs (release by default), write
      modelDescriptions/<Identifier>.xml and DIR/<Identifier>.fmu
      (DIR defaults to dist) for the named blocks, or for all of them
  fmu-pack xml [--check]
      write every modelDescriptions/<Identifier>.xml, or with --check
      only compare them with the declarations (exit 1 on a difference)
  fmu-pack list [--json]
      every block: identifier, library, GUID, variable counts; with
      --json one JSON array of the same plus each block's IMPACT name
      (read by tools/docs-site and the impact_fmu wheel)
  fmu-pack show FILE.fmu
      the interface of any FMI 2.0 FMU
  fmu-pack system [--check] [--out DIR] [--fmus DIR] [--step H] [--container DIR] FILE.json
      check a system description (tools/systems/README.md) against the
      blocks, then write DIR/<name>.ssp (SSP 1.0, the FMUs inside) and
      DIR/<name>.fmu (the whole system as one FMU: fmpy's FMU container);
      the FMUs are read from --fmus (both folders default to dist); --step
      replaces the experiment's step (the container's internal step);
      --container is fmpy's container_fmu folder (default: in .venv);
      --check only checks
  fmu-pack help

exit status: 0 success, 1 failure or difference, 2 bad usage or unknown block";

/// Why a command stopped; each maps to an exit status.
enum Failure {
    /// Bad arguments: exit status 2, with the usage.
    Usage(String),
    /// A block name that is not a block: exit status 2, with the known ones.
    UnknownBlock(String),
    /// Anything else: exit status 1.
    Failed(String),
}

impl From<String> for Failure {
    fn from(message: String) -> Self {
        Failure::Failed(message)
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("build") => build(&args[1..]),
        Some("xml") => model_descriptions(&args[1..]),
        Some("list") => list(&args[1..]),
        Some("show") => show_fmu(&args[1..]),
        Some("system") => system(&args[1..]),
        Some("help" | "-h" | "--help") => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(Failure::Usage(format!("unknown command \"{other}\""))),
        None => Err(Failure::Usage("no command given".into())),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(message)) => {
            eprintln!("fmu-pack: {message}\n\n{USAGE}");
            ExitCode::from(2)
        }
        Err(Failure::UnknownBlock(message)) => {
            eprintln!("fmu-pack: {message}");
            ExitCode::from(2)
        }
        Err(Failure::Failed(message)) => {
            eprintln!("fmu-pack: {message}");
            ExitCode::FAILURE
        }
    }
}

fn model_descriptions_dir() -> PathBuf {
    fmu_pack::workspace_root().join(MODEL_DESCRIPTIONS_DIR)
}

/// `fmu-pack build`.
fn build(args: &[String]) -> Result<(), Failure> {
    let mut profile = Profile::Release;
    let mut out_dir = PathBuf::from("dist");
    let mut names = Vec::new();
    let mut rest = args.iter();
    while let Some(arg) = rest.next() {
        match arg.as_str() {
            "--release" => profile = Profile::Release,
            "--debug" => profile = Profile::Debug,
            "--out" => {
                out_dir = rest.next().ok_or_else(|| Failure::Usage("--out needs a directory".into()))?.into();
            }
            _ if arg.starts_with("--out=") => out_dir = arg["--out=".len()..].into(),
            _ if arg.starts_with('-') => return Err(Failure::Usage(format!("unknown option \"{arg}\""))),
            _ => names.push(arg.clone()),
        }
    }
    let blocks = select(&all_blocks(LIBRARIES), &names).map_err(Failure::UnknownBlock)?;

    // Everything that can fail on a declaration is done before the
    // (slower) cargo build.
    struct Prepared {
        block: PackagedBlock,
        info: fmu_runtime::ModelInfo,
        model_description: String,
        documentation: String,
    }
    let mut prepared = Vec::with_capacity(blocks.len());
    for block in &blocks {
        let info = fmu_pack::describe_for_xml(block)?;
        let model_description = xml::model_description(&info)?;
        let documentation = doc::render(&info, block.library.name)?;
        prepared.push(Prepared { block: *block, info, model_description, documentation });
    }

    let mut libraries: Vec<&'static Library> = Vec::new();
    for block in &blocks {
        if !libraries.iter().any(|l| l.name == block.library.name) {
            libraries.push(block.library);
        }
    }
    let workspace = fmu_pack::workspace_root();
    let cdylib_paths = cargo_build::build_cdylibs(&workspace, &libraries, profile)?;
    let mut binaries = Vec::with_capacity(libraries.len());
    for path in &cdylib_paths {
        binaries.push(std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?);
    }
    let binary_of = |library: &Library| {
        let position = libraries.iter().position(|l| l.name == library.name).expect("library was built");
        &binaries[position][..]
    };

    let generated: Vec<(String, String)> = prepared
        .iter()
        .map(|p| (fmu_pack::model_description_file(p.block.identifier()), p.model_description.clone()))
        .collect();
    let updated = fmu_pack::write_model_descriptions(&model_descriptions_dir(), &generated, false)?;
    for difference in &updated {
        println!("{}", difference.action());
    }

    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let total = prepared.len();
    for (i, p) in prepared.iter().enumerate() {
        let identifier = p.block.identifier();
        let file_name = format!("{identifier}.fmu");
        let resources = p.info.resources.iter().map(|r| (r.file_name, r.contents.as_bytes())).collect();
        let size = fmu::write(
            &out_dir.join(&file_name),
            &fmu::FmuContents {
                model_identifier: identifier,
                model_description: &p.model_description,
                binary: binary_of(p.block.library),
                resources,
                documentation: &p.documentation,
            },
        )
        .map_err(|e| format!("{file_name}: {e}"))?;
        println!("[{}/{total}] {file_name} ({} KiB)", i + 1, size.div_ceil(1024));
    }
    println!("{total} FMU{} in {}", if total == 1 { "" } else { "s" }, out_dir.display());
    Ok(())
}

/// `fmu-pack xml [--check]`.
fn model_descriptions(args: &[String]) -> Result<(), Failure> {
    let check = match args {
        [] => false,
        [flag] if flag == "--check" => true,
        [other, ..] => return Err(Failure::Usage(format!("unexpected argument \"{other}\""))),
    };
    let generated = fmu_pack::generate_model_descriptions(&all_blocks(LIBRARIES))?;
    let dir = model_descriptions_dir();
    if check {
        let differences = fmu_pack::compare_model_descriptions(&dir, &generated, true);
        if differences.is_empty() {
            println!("{} model descriptions match the declarations", generated.len());
            return Ok(());
        }
        for difference in &differences {
            println!("{difference}");
        }
        return Err(Failure::Failed(format!(
            "{} of the model descriptions differ; run `cargo run -p fmu-pack -- xml` and commit the result",
            differences.len()
        )));
    }
    let changes = fmu_pack::write_model_descriptions(&dir, &generated, true)?;
    for change in &changes {
        println!("{}", change.action());
    }
    println!("{} model descriptions in {}, {} updated", generated.len(), dir.display(), changes.len());
    Ok(())
}

/// `fmu-pack list [--json]`.
fn list(args: &[String]) -> Result<(), Failure> {
    let json = match args {
        [] => false,
        [flag] if flag == "--json" => true,
        [extra, ..] => return Err(Failure::Usage(format!("unexpected argument \"{extra}\""))),
    };
    let header = ["identifier", "library", "GUID", "parameters", "inputs", "outputs", "locals", "states"];
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut listing = Vec::new();
    for block in all_blocks(LIBRARIES) {
        let info = fmu_pack::describe(&block)?;
        let count = |causalities: &[Causality]| {
            info.variables.iter().filter(|v| causalities.contains(&v.spec.causality)).count()
        };
        let counts = [
            count(&[Causality::Parameter, Causality::CalculatedParameter]),
            count(&[Causality::Input]),
            count(&[Causality::Output]),
            count(&[Causality::Local]),
            info.states.len(),
        ];
        // The table's columns under the same names, plus the IMPACT name,
        // which the table leaves out for width.
        let mut object = serde_json::Map::new();
        object.insert("identifier".into(), block.identifier().into());
        object.insert("library".into(), block.library.name.into());
        object.insert("impactName".into(), xml::one_line(info.documentation.impact_name).into());
        object.insert("GUID".into(), info.guid.clone().into());
        for (key, n) in header[3..].iter().zip(counts) {
            object.insert(key.to_string(), n.into());
        }
        listing.push(serde_json::Value::Object(object));
        let mut row = vec![block.identifier().to_string(), block.library.name.to_string(), info.guid.clone()];
        row.extend(counts.iter().map(usize::to_string));
        rows.push(row);
    }
    if json {
        let text = serde_json::to_string_pretty(&listing).map_err(|e| Failure::Failed(e.to_string()))?;
        println!("{text}");
        return Ok(());
    }
    let mut widths: Vec<usize> = header.iter().map(|h| h.len()).collect();
    for row in &rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.len());
        }
    }
    let print_row = |cells: &[&str]| {
        let line: Vec<String> = cells.iter().zip(&widths).map(|(c, w)| format!("{c:<w$}")).collect();
        println!("{}", line.join("  ").trim_end());
    };
    print_row(&header);
    for row in &rows {
        print_row(&row.iter().map(String::as_str).collect::<Vec<_>>());
    }
    println!("{} blocks in {} libraries", rows.len(), LIBRARIES.len());
    Ok(())
}

/// `fmu-pack show FILE.fmu`.
fn show_fmu(args: &[String]) -> Result<(), Failure> {
    let [file] = args else {
        return Err(Failure::Usage("show needs exactly one .fmu file".into()));
    };
    let path = Path::new(file);
    let model_description = fmu::read_entry(path, "modelDescription.xml")?;
    print!("{}", show::describe(&model_description));
    println!("\nfiles");
    for name in fmu::entry_names(path)? {
        println!("  {name}");
    }
    Ok(())
}

/// `fmu-pack system FILE.json`.
fn system(args: &[String]) -> Result<(), Failure> {
    use fmu_pack::system::{self, ContainerRuntime};
    let (mut file, mut check, mut step, mut container) = (None, false, None, None);
    let (mut out_dir, mut fmus_dir) = (PathBuf::from("dist"), PathBuf::from("dist"));
    let mut rest = args.iter();
    while let Some(arg) = rest.next() {
        let mut value = |what: &str| rest.next().cloned().ok_or_else(|| Failure::Usage(format!("{arg} needs {what}")));
        match arg.as_str() {
            "--check" => check = true,
            "--out" => out_dir = value("a directory")?.into(),
            "--fmus" => fmus_dir = value("a directory")?.into(),
            "--container" => container = Some(PathBuf::from(value("a directory")?)),
            "--step" => {
                let text = value("a step size in seconds")?;
                match text.parse::<f64>() {
                    Ok(h) if h > 0.0 && h.is_finite() => step = Some(h),
                    _ => return Err(Failure::Usage(format!("--step {text}: not a step size > 0"))),
                }
            }
            _ if arg.starts_with('-') => return Err(Failure::Usage(format!("unknown option \"{arg}\""))),
            _ if file.is_none() => file = Some(PathBuf::from(arg)),
            _ => return Err(Failure::Usage(format!("unexpected argument \"{arg}\""))),
        }
    }
    let file = file.ok_or_else(|| Failure::Usage("system needs a description file".into()))?;
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut system = system::load(&text, &all_blocks(LIBRARIES)).map_err(|e| format!("{}: {e}", file.display()))?;
    if let Some(h) = step {
        system.experiment.step_size = h;
    }
    println!(
        "{}: {} components of {} blocks, {} connections; exposes {} outputs and {} parameters",
        system.name,
        system.components.len(),
        system.identifiers().len(),
        system.connections.len(),
        system.outputs.len(),
        system.parameters.len()
    );
    if check {
        return Ok(());
    }
    let fmus = system::read_fmus(&system, &fmus_dir)?;
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let ssp = out_dir.join(format!("{}.ssp", system.name));
    let size = fmu::write_whole(&ssp, &system::ssp_archive(&system, &fmus)?)?;
    println!("wrote {} ({} KiB)", ssp.display(), size.div_ceil(1024));
    let runtime = ContainerRuntime::find(container.as_deref())?;
    let container_fmu = out_dir.join(format!("{}.fmu", system.name));
    let size = fmu::write_whole(&container_fmu, &system::container_archive(&system, &fmus, &runtime)?)?;
    println!("wrote {} ({} KiB; fmpy's container {})", container_fmu.display(), size.div_ceil(1024), runtime.version);
    Ok(())
}
