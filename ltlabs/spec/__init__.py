"""ltlabs.spec"""
