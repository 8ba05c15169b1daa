//! `render`: a picture of a mesh, coloured by a field or a quality measure. The
//! drawing is meshmorph-render's; this reads the file, parses the flags and writes
//! the picture through the run's one write path.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use meshmorph_io::Registry;
use meshmorph_render::{
    draw, inverted_cells, Clip, ColourBy, ColourMap, Colouring, Options, PictureFormat, View,
};

#[derive(Args)]
pub(crate) struct RenderArgs {
    /// The mesh (- for standard input, with --from).
    pub input: PathBuf,
    /// The picture: .png or .svg (- for standard output, with --format).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Colour by a point or cell array (vectors by magnitude, NAME[k] for one
    /// component), `displacement` (a morph's output), or quality:MEASURE.
    #[arg(long, alias = "colour", value_name = "FIELD")]
    pub color: Option<String>,
    /// Colour map: viridis, plasma, inferno, magma, cividis, turbo, red-blue,
    /// spectral, greys, blues.
    #[arg(long, alias = "cmap", default_value = "viridis", value_name = "NAME")]
    pub colormap: String,
    /// The colour bar's range LO:HI (default: the field's least and greatest).
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub range: Option<String>,
    /// x, y, z (seen from +x, ...), -x, -y, -z, iso, or "AZIMUTH,ELEVATION" in
    /// degrees (default: square on to a flat mesh, else iso).
    #[arg(long, default_value = "auto", allow_hyphen_values = true)]
    pub view: String,
    /// Draw every cell's edges.
    #[arg(long)]
    pub edges: bool,
    /// Picture size in pixels.
    #[arg(long, default_value = "800x600", value_name = "WxH")]
    pub size: String,
    /// A title above the mesh.
    #[arg(long)]
    pub title: Option<String>,
    /// Draw only the cells on one side of a plane, to see inside: x=0.5 keeps
    /// x <= 0.5, `x>0.5` the other side.
    #[arg(long, value_name = "PLANE")]
    pub clip: Option<String>,
    /// png or svg (overrides the extension).
    #[arg(long, value_parser = ["png", "svg"])]
    pub format: Option<String>,
    /// Input format (overrides the extension): see `meshmorph formats`.
    #[arg(long)]
    pub from: Option<String>,
    /// Read option KEY=VALUE, repeatable (see `meshmorph formats`).
    #[arg(short = 'I', long = "read-option", value_name = "KEY=VALUE")]
    pub read_options: Vec<String>,
    /// Print what was drawn as JSON on standard output.
    #[arg(long)]
    pub json: bool,
}

/// The picture options the flags describe.
pub(crate) fn options(args: &RenderArgs) -> anyhow::Result<Options> {
    let (w, h) = args
        .size
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)))
        .ok_or_else(|| anyhow::anyhow!("--size '{}' is not WIDTHxHEIGHT", args.size))?;
    let range = args
        .range
        .as_deref()
        .map(|r| {
            r.split_once(':')
                .and_then(|(a, b)| {
                    Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?))
                })
                .filter(|(a, b)| a.is_finite() && b.is_finite() && b > a)
                .ok_or_else(|| anyhow::anyhow!("--range '{r}' is not LO:HI with LO < HI"))
        })
        .transpose()?;
    Ok(Options {
        width: w,
        height: h,
        view: args.view.parse::<View>().map_err(anyhow::Error::msg)?,
        edges: args.edges,
        title: args.title.clone(),
        colour_map: args
            .colormap
            .parse::<ColourMap>()
            .map_err(anyhow::Error::msg)?,
        clip: args
            .clip
            .as_deref()
            .map(|c| c.parse::<Clip>().map_err(anyhow::Error::msg))
            .transpose()?,
        range,
        extent: None,
    })
}

pub(crate) fn run(registry: &Registry, args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let options = options(args)?;
    if args.json && args.output.as_os_str() == "-" {
        anyhow::bail!("the picture and --json cannot share standard output: give -o a file");
    }
    let format = match &args.format {
        Some(f) => PictureFormat::from_name(f),
        None => PictureFormat::from_path(&args.output),
    }
    .ok_or_else(|| {
        anyhow::anyhow!(
            "{}: a picture is .png or .svg (or give --format)",
            args.output.display()
        )
    })?;
    let colour_by = args
        .color
        .as_deref()
        .map(|c| c.parse::<ColourBy>().map_err(anyhow::Error::msg))
        .transpose()?;
    let read_options = crate::parse_options(&args.read_options)?;
    let mut run = crate::new_run();
    run.input(&args.input)?;
    let out = run.output(&args.output)?;
    let mesh =
        registry.read_into_run(&mut run, &args.input, args.from.as_deref(), &read_options)?;
    let colouring = match &colour_by {
        Some(by) => by
            .colouring(&mesh)
            .map_err(|e| anyhow::anyhow!("{}: {e}", args.input.display()))?,
        None => Colouring::Plain,
    };
    let inverted = inverted_cells(&mesh);
    let picture = draw(&mesh, &colouring, &inverted, &options)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.input.display()))?;
    run.stage_bytes(out, &format.encode(&picture)?)?;
    crate::print_warnings(&mut run);
    run.commit()?;
    let range = picture.bar.as_ref().map(|b| b.range);
    if args.json {
        let summary = serde_json::json!({
            "input": args.input.display().to_string(),
            "output": args.output.display().to_string(),
            "width": picture.width,
            "height": picture.height,
            "faces": picture.shapes.len(),
            "colour": colour_by.as_ref().map(|c| c.to_string()),
            "range": range.map(|(a, b)| [a, b]),
            "inverted": picture.marked,
            "inverted_drawn": picture.marked_drawn,
        });
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else if args.output.as_os_str() != "-" {
        let coloured = match (&colour_by, range) {
            (Some(c), Some((a, b))) => format!(
                ", {c} {} .. {}",
                meshmorph_render::tick_label(a),
                meshmorph_render::tick_label(b)
            ),
            _ => String::new(),
        };
        say!(
            "{} -> {}: {}x{}, {} faces{coloured}",
            args.input.display(),
            args.output.display(),
            picture.width,
            picture.height,
            picture.shapes.len()
        );
    }
    if picture.marked > 0 {
        let hidden = picture.marked - picture.marked_drawn;
        say!(
            "meshmorph: {} inverted cells outlined in red{}",
            picture.marked,
            if hidden > 0 {
                format!(
                    " ({hidden} inside the mesh, not on the drawn surface: --clip shows inside)"
                )
            } else {
                String::new()
            }
        );
    }
    Ok(ExitCode::SUCCESS)
}
