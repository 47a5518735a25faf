import os
from typing import Optional, Sequence, Union

import openturns as ot

def function(
    base: Optional[Union[str, os.PathLike[str]]],
    paths: Sequence[str],
    metrics: Union[str, Sequence[str]],
    backend: str = "cpu",
    threads: Optional[int] = None,
) -> ot.Function: ...
