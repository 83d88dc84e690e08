"""KAXAN ROV simulator, everything but the 3D view: installed as ``kaxan.runner``.

Sub-packages, lowest layer first; each imports only from the layers above it in this list:

* ``common``  -- OS helpers, the input-file reader, errors and exit statuses, CLI number types,
                 locked/atomic outputs, the thesis' step-response metrics (no kaxan imports)
* ``fmi``     -- opening and stepping FMUs and systems at run time: the archive check, one fmpy
                 session, the state guard, the co-simulation master
* ``build``   -- ``kaxan build``: rumoca, normalisation, patches of the generated C, binaries (common)
* ``crosscheck`` -- ``kaxan validate``: the FMUs and systems in fmpy, libcosim, the plain-C host,
                 fmuCheck, fmusim, an SSP in Ecos and FMPy (common, fmi, build)
* ``export``  -- ``kaxan export``: a system as an SSP archive or as one container FMU (common, fmi)
* ``thesis``  -- what the thesis says: its transcribed tables, an independent numpy model, its MSD tables
* ``formats`` -- what the parts exchange: scenario and exercise files, telemetry CSV, the
  viewer's UDP stream, the window's control channel, the instructor's commands
* ``controls`` -- the key map, pad mappings and the pad/keyboard reader (common only; the viewer
  window uses it too)
* ``training`` -- exercises judged step by step: altitude and contacts, objectives, events, the
  score from the metrics, the report card and ``kaxan report`` (common, formats)
* ``instructor`` -- ``kaxan instructor``: the instructor's console (terminal UI and one-shot
  commands) for a running simulation (common, formats)
* ``sweep``   -- ``kaxan sweep`` and ``kaxan table44``: batch runs, metrics, results, reports
* ``records`` -- trainee records: the attempts' database (SQLAlchemy, Alembic migrations), the
                 checks of what a station sends, the centre's questions, accounts (common, formats)
* ``centre``  -- ``kaxan server``: the API and the instructor's pages, the stations' live link;
                 the station's side of ``kaxan run --trainee`` (common, formats, records, instructor)
* ``live``    -- ``kaxan run`` and ``kaxan plot``: the trainee's real-time loop, the exercise
  picker, restarts and the report card at the end, the instructor port and its injects; it hands
  each attempt to ``centre`` (a few lines in ``live/run.py``)

``cli`` maps each ``kaxan`` verb to the module that implements it; ``bench`` measures all of
them and ``claims`` measures again every number the docs publish; both may import anything.
Nothing imports ``live`` but ``cli`` and ``bench``.
"""
