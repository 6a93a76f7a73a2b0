# Per-step wall times for the CI log (sourced by scripts/test.sh and .ci/run): `step NAME`
# ends the step before it, printing "== step PREVIOUS: N s", and starts NAME; the last step
# ends when the shell exits (also on failure, so a log shows where the time went).
_STEP_NAME=
_STEP_T0=$SECONDS
_step_end() {
  if [ -n "$_STEP_NAME" ]; then echo "== step $_STEP_NAME: $((SECONDS - _STEP_T0)) s"; fi
  _STEP_NAME=
}
step() {
  _step_end
  _STEP_NAME=$1
  _STEP_T0=$SECONDS
  echo "== $1"
}
trap _step_end EXIT
