"""``nlqr codegen``: write one model's SDRE step as C99 (one ``.c``, one ``.h``)."""

from __future__ import annotations

from pathlib import Path

import click

from ._paths import writable_dir

__all__ = ["codegen_command"]


@click.command("codegen")
@click.argument("model")
@click.option(
    "--out",
    type=click.Path(path_type=Path, file_okay=False),
    required=True,
    help="Directory to write nlqr_<name>.c and nlqr_<name>.h into.",
)
@click.option("--name", default=None, help="Model name in the file and function names.")
def codegen_command(model: str, out: Path, name: str | None) -> None:
    """Generate the C SDRE step of MODEL: 'quarter-car' (the seed's SDW quarter car)
    or MODULE:OBJECT (a SymbolicCost, a (plant, cost) pair, or a function returning
    one; MODULE a dotted name or a .py file)."""
    from ..codegen import generate_c, write_c
    from ..codegen._resolve import resolve_model

    if model == "quarter-car":
        from ..plants import QuarterCar, sdw_cost

        cost, default = sdw_cost(QuarterCar()), "quarter_car"
    else:
        cost, default = resolve_model(model)
    code = generate_c(cost, name=name or default)  # type: ignore[arg-type]
    header, source = write_c(code, writable_dir(out))
    click.echo(f"wrote {header}")
    click.echo(f"wrote {source}")
    click.echo(
        f"{code.prefix}_step: n = {code.n_states}, m = {code.n_inputs}, "
        f"state {code.state_bytes} bytes"
    )
