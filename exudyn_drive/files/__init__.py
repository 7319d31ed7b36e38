"""Files the package writes: every file lands complete or not at all, a run's files land together.

- `atomic`: one file through a temporary name and a rename (`write_atomic`, `save_figure_atomic`);
  `OutputError` for every failure to write, naming the file and the reason.
- `names`: the package's own temporary names (``.exudyn-drive-<kind>-<pid>-<host>-...``) and the
  cleaning of dead runs' leftovers (never a user's file, never a live run's).
- `lock`: an exclusive lock per output folder (`output_lock`; a second run is refused).
- `folder`: `prepare_output_dir` (create, or accept with overwrite; refuse a file or an empty name);
  `check_output_file` (a file a command writes at its end, checked before the work).
- `manifest`: ``manifest.json``, the list of a result's files with sizes and SHA-256
  (`verify_output`: whether a folder holds a complete result).
- `transaction`: `output_transaction`, a run's files staged privately and moved into place
  together, the manifest last; a failure leaves the previous result.
"""
from .atomic import OutputError, atomic_path, deferred_interrupts, save_figure_atomic, write_atomic
from .folder import check_folder_name, check_output_file, prepare_output_dir
from .lock import holds_lock, output_lock
from .manifest import MANIFEST, verify_output
from .names import LOCK_NAME, TMP_PREFIX, clean_dead_leftovers, is_own_name
from .transaction import OutputTransaction, output_transaction

__all__ = ["LOCK_NAME", "MANIFEST", "OutputError", "OutputTransaction", "TMP_PREFIX", "atomic_path",
           "check_folder_name", "check_output_file", "clean_dead_leftovers", "deferred_interrupts", "holds_lock", "is_own_name",
           "output_lock", "output_transaction", "prepare_output_dir", "save_figure_atomic", "verify_output",
           "write_atomic"]
