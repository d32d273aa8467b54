"""The physics twin: the real strut firmware and the real navigation daemon on the torch physics."""
