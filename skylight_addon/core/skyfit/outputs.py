"""A fit's files: ``fit.json`` (the ranking, residuals, fitted parameters, sun, masks), ``fit.png``
(the photograph's patch luminances beside the fitted sky's, and their residual) and
``residual.png`` (the residual map alone), written atomically into one folder, all or none."""

from pathlib import Path

from ..atomic import check_new_folder, check_writable, make_folder, write_json
from ..errors import SkylightError
from ..imageio.png import write_png
from ..provenance import Provenance
from .figures import fit_figure, residual_figure

#: The files a fit writes, by role.
NAMES = {"json": "fit.json", "figure": "fit.png", "residual": "residual.png"}


def fit_output_paths(out_dir, inputs=(), overwrite=False):
    """The outputs' paths in a folder, checked before any work.

    Parameters
    ----------
    out_dir : str or path-like
        The folder for fit.json, fit.png and residual.png; made when written.
    inputs : sequence of str or path-like
        The fit's input files, none of which may be an output.
    overwrite : bool
        Allow outputs that exist already.

    Returns
    -------
    dict
        {"json", "figure", "residual": Path}.

    Raises
    ------
    SkylightError
        When the folder cannot be made, an output exists (without ``overwrite``), or an output or
        the folder is an input.
    """
    folder = Path(out_dir)
    for given in inputs:
        if given and Path(given).resolve() == folder.resolve():
            raise SkylightError(f"--out {out_dir} is the input picture {given}; give a folder "
                                "for the fit's outputs")
    check_new_folder(folder)
    paths = {role: folder / name for role, name in NAMES.items()}
    for path in paths.values():
        for given in inputs:
            if given and Path(given).resolve() == path.resolve():
                raise SkylightError(f"output {path} is an input of the fit; choose another "
                                    "--out folder")
        check_writable(path, overwrite, new_folder=True)
    return paths


def write_fit(result, out_dir, command="", overwrite=False, inputs=()):
    """Write fit.json, fit.png and residual.png (module docstring), all or none.

    Parameters
    ----------
    result : SkyFit
        The fit (`core.skyfit.fit.fit_sky`).
    out_dir : str or path-like
        The folder.
    command : str
        The command line, for the provenance record.
    overwrite : bool
        Allow outputs that exist already.
    inputs : sequence of str or path-like
        Further inputs, recorded and never overwritten.

    Returns
    -------
    dict
        {"json", "figure", "residual": Path} written.

    Raises
    ------
    SkylightError
        For the checks of `fit_output_paths`, or an output that cannot be written.
    """
    obs = result.observation
    paths = fit_output_paths(out_dir, [obs.image, *inputs], overwrite)
    document = result.as_dict()
    provenance = Provenance.of(command, sky=f"fit:{obs.image}",
                               inputs=[p for p in (obs.image, *inputs) if p],
                               settings={"best": result.best.label, "rank_by": result.rank_by})
    make_folder(out_dir)
    photo, model = obs.patch_lum, result.best.patch_model
    write_png(paths["figure"], fit_figure(photo, model, result.best.label), provenance,
              overwrite=overwrite)
    write_png(paths["residual"], residual_figure(photo, model), provenance, overwrite=overwrite)
    write_json(paths["json"], document, overwrite=overwrite, provenance=provenance)
    return paths
