"""granwall.model"""
