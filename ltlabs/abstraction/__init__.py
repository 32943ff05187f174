"""ltlabs.abstraction"""
