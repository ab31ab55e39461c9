"""What both processes share that is not a wire format (those are in `protocol/`): the
"field=value: allowed …" error type, the Linux timerfd and real-time scheduling where the OS
allows it. Nothing here knows the box or the controller."""
