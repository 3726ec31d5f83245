"""The LCM types of stc-drake: the `.lcm` sources here and, in `stc_lcm/`, what
`lcm-gen --python` makes of them (regenerate with `python -m stc_drake.hardware.messages`)."""
