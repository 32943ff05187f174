"""ltlabs.sim"""
